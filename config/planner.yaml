# Collocation planner settings. Loaded into evtol_wind_planner.config.PlannerConfig.
# The ROS nodes read their own parameters from config/planner_node.yaml; this file is the core's.
transcription:
  scheme: hermite_simpson           # hermite_simpson | radau
  segments: 16                      # mesh intervals; energy within 1e-6 of a 4x finer mesh on the paper's routes
  radau_degree: 3                   # collocation points per interval when scheme = radau
  end_clustering: 0.5               # speed=free: 0 uniform mesh .. 1 cosine-clustered toward both ends
  start_intervals: 8                # a plan from a state in flight: this many more intervals on ...
  start_fraction: 0.05              #   ... the first 5 % of the flight (the turn from the state's heading:
                                    #   90 deg off the route missed by 492 m in the re-simulation at 16 uniform
                                    #   intervals, 23 m at 64, 6 m at 128)
limits:
  min_airspeed_mps: 15.0            # speed=free lower bound
  max_airspeed_mps: 95.0            # speed=free upper bound; P_max binds first (about 89 m/s in calm air)
  max_bank_rad: 0.5236              # |phi| <= 30 deg
  max_turn_rate_radps: 0.2          # |dpsi/dt| bound; keeps IPOPT away from wild iterates
  max_acceleration_mps2: 1.0        # speed=free: |dV/dt| bound (passenger comfort, about 0.1 g)
  min_along_track_speed_mps: 1.0    # great_circle mode: ground speed along the track stays positive
  max_route_length_m: 185200.0      # 100 nm: the paper's missions are < 60 mi; Table 6 as printed is 70 nm
  min_route_length_m: 100.0         # end points closer than this are "identical"
ipopt:
  tol: 1.0e-9
  acceptable_tol: 1.0e-6
  acceptable_constr_viol_tol: 1.0e-8 # an "acceptable" point must still satisfy the dynamics, P_max, bank (IPOPT's default: 1e-2)
  max_iter: 200
  mu_strategy: adaptive
  print_level: 0
  linear_solver: mumps
checks:
  resim_rtol: 1.0e-7                # CVODES (Adams) tolerances of the independent re-simulation: its own error
  resim_atol: 1.0e-8                #   (~0.2 m on 30 nm) stays 200x below the miss it checks (0.1 % of the route)
  max_resim_miss_fraction: 1.0e-3   # miss distance / route length above this: the plan is rejected
  max_resim_energy_rel: 1.0e-3      # |re-simulated - planned energy| / planned above this: rejected too
  local_optimum_tolerance: 1.0e-6   # wind_optimal worse than the baseline by more than this (relative): retry
  baseline_samples: 401             # quadrature points along the geodesic for the optimizer-free baseline
  outside_forecast: warn            # a flight departing/arriving outside a multi-epoch forecast's time span:
                                    #   warn (wind held at the first/last epoch; report WARN) | error (WIND_COVERAGE)
model:
  include_wind_rate_terms: false    # eqs. 1-2 dW/dt terms (cruise and full profiles); the paper sets them to zero (Section III.B)
airspace:                           # keep-out zones (evtol_wind_planner/airspace.py, README "Airspace")
  margin_m: 100.0                   # NLP: collocation points stay this far outside every zone (covers the path between them)
  smoothing_m: 20.0                 # polygon rows: log-sum-exp length; adds at most smoothing ln 3 (22 m) to the margin
  guess_clearance_m: 250.0          # candidate paths (initial guesses) keep this far from zones (> margin + smoothing ln 3)
  max_detour_factor: 1.5            # zones outside the ellipse of paths <= this x the route cost nothing
  plausible_duration_factor: 1.5    # time windows: a zone active within t0 .. t0 + this x the great-circle duration is enforced
  max_candidates: 4                 # candidate paths per plan (the shortest distinct ways around)
  candidate_window: 0.03            # solve those flown (wind triangle) within this fraction of the fastest's time
  max_sided_zones: 3                # zones on the great circle whose left/right sides are enumerated (2^n side choices)
  max_slots: 64                     # NLP zone slots (circles, triangles) above which the request is refused
  resim_points_per_interval: 8      # dense re-simulation outputs per mesh interval for the clearance check
  max_tightenings: 2                # a dense-check intrusion re-solves with that zone's margin grown by 2 depth + margin_m
  check_step_m: 10.0                # the re-simulated track is densified to this step before the shapely check
wind_window:                        # gridded winds: the NLP sees a route-aligned window resampled at solve time
  along_points: 12                  # uniform cubic B-spline coefficients along the track  } the NLP's structure:
  cross_points: 7                   #   ... and across it                                   } independent of the grid
  min_epochs: 2                     # time slices of a multi-epoch forecast (more if the flight spans more epochs)
  along_margin: 0.1                 # window beyond each end point (route lengths)
  half_width: 0.25                  # cross-track half width (route lengths); widened when the path presses on it
  oversample: 3                     # least-squares fit samples per coefficient spacing
  edge_fraction: 0.8                # a path beyond this fraction of the half width (or margin) outgrows the window
  widen_factor: 2.0                 # ... and is re-solved in a window this much wider
  max_widenings: 3                  # after that many widenings the plan carries a warning
  span_factor: 1.5                  # epochs selected to cover this multiple of the great-circle flight time
full_mission:                       # profile: full (phases.py); the paper plans the cruise only: assumptions unless cited
  hover_min_s: 15.0                 # takeoff and landing hover, each at least (assumption)
  hover_max_s: 120.0                #   and at most
  vertical_climb_height_m: 15.24    # vertical climb/descent above the pad: 50 ft obstacle clearance (assumption)
  max_climb_rate_mps: 5.08          # 1000 ft/min (assumption, a passenger-comfort rate)
  max_descent_rate_mps: 5.08        # 1000 ft/min (assumption); VRS limits below apply on top
  max_vertical_acceleration_mps2: 1.0   # |dV_z/dt| (assumption, as limits.max_acceleration_mps2)
  vrs_max_descent_rate_vh: 0.25     # descent rate at low forward speed, in v_h: momentum theory fails between
                                    #   0 and -2 v_h in axial descent (Leishman 2006, Sec. 2.13); Johnson,
                                    #   NASA/TP-2005-213477 (2005) Table 4: VRS inflow from 0.2 v_h, unstable
                                    #   ~0.45-1.5 v_h; small multirotors ~0.4 v_h (arXiv:1909.09069)
  vrs_clear_forward_speed_vh: 1.0   # forward speed (in v_h) above which the VRS region is left (Johnson 2005,
                                    #   Table 4: none at >= 0.95 v_h; rounded up)
  vrs_descent_rate_slope: 1.0       # extra descent rate allowed per m/s of forward speed beyond that (our
                                    #   assumption; stricter than Johnson's model, which has no VRS there)
  vrs_smoothing_mps: 0.5            # softplus width joining the two lines (a smooth constraint for IPOPT)
  airspeed_floor_mps: 0.01          # |v| = sqrt(V^2 + floor^2) keeps hover differentiable (power error < 1e-6)
  phase_min_s: 2.0                  # every climb/transition/descent phase lasts within these bounds
  phase_max_s: 1800.0
  transition_max_s: 240.0           # the climbing transition at most (a mean climb >= ~2 m/s to 1600 ft): without
                                    #   it the optimum is a near-flat cruise-climb over the whole route (ill-posed)
  descent_max_s: 300.0              # the descent at most (the same reason)
  hover_segments: 2                 # mesh intervals per phase (Hermite-Simpson)
  vertical_segments: 6
  transition_segments: 24
  induced_velocity: implicit        # eq. 10 in the NLP: implicit (v_i / v_h a variable at every sample, the
                                    #   quartic's residual an equality row; mission_ocp.py) | explicit (closed-form
                                    #   start + unrolled Newton steps, power.NLP_FLIGHT_NEWTON_STEPS). Measured on
                                    #   the NY headwind route: the Hessian 0.41 M SX instructions against 1.35 M,
                                    #   an iteration 11.6 against 20.7 ms, the NLP built in 2.0 against 4.1 s, the
                                    #   same energy to 2e-15
  warm_from_last: false             # true: start a plan from the last solution of the same NLP if it is near:
                                    #   5-20 instead of ~50 iterations, but the result then depends on the history
                                    #   (measured up to 2e-5 of the energy either way: other local optima)
  warm_from_last_max_shift_m: 5000.0          # near: both end points moved by at most this, and the wind at the
  warm_from_last_max_wind_change_mps: 2.0     #   origin, midpoint and destination by at most this. Measured on
                                    #   the KEWR route: shifts of 2-20 km took 3-18 iterations (cold 38-62); a
                                    #   wind 10-20 m/s different 59-245 (cold 34-97), 1 m/s 12 (52); from another
                                    #   of the paper's routes up to 500, accepted optima 2-4 % dearer
  monotone_altitude: true           # the climbing transition never descends and the descent never climbs (a
                                    #   departure/arrival profile). Without it the optimum on the paper's
                                    #   tailwind routes and Table 7's climbs to ~150 m, dives ~100 m to gain
                                    #   speed and climbs again: < 0.08 % of the mission energy (measured)
  mu_strategy: monotone             # IPOPT's barrier update for this NLP (the cruise keeps ipopt.mu_strategy):
                                    #   on the paper's routes monotone took 43-63 iterations where adaptive took
                                    #   86-500 (NY tailwind: MAX_ITERATIONS), the same energies to 0.01 MJ.
                                    #   Cold starts only: a warm start uses ipopt.mu_strategy (adaptive: 5-6
                                    #   iterations from the last route's solution, monotone ~20)
  mu_init: 1.0e-4                   # IPOPT's initial barrier parameter of a cold start (a warm one starts at 1e-6).
                                    #   Over the refactoring pin's 30 full cases IPOPT's 0.1 took 2723 iterations
                                    #   (median 3.1 s a cached plan), 1e-3 1495 (1.5 s), 1e-4 1478 (1.45 s, the
                                    #   slowest 113 instead of 193), the same statuses, energies within +0.006 %
                                    #   / -0.02 %. A better primal guess did not help: even the solution itself
                                    #   as the guess took 99-158 iterations from 0.1 (22-37 from 1e-6)
  altitude: fixed                   # fixed (aircraft cruise_altitude_m, 1600 ft) | optimal (within the band below)
  min_cruise_altitude_m: 304.8      # 1000 ft MSL
  max_cruise_altitude_m: 914.4      # 3000 ft MSL
  altitude_tolerance_m: 3.0         # altitude: optimal stops when the bracket is this narrow
  surfaces: true                    # approach and departure surfaces as hard constraints: within surface_extent_m
  surface_slope: 8.0                #   of a pad the path stays above a surface rising 1 in surface_slope from the
  surface_extent_m: 1219.2          #   edge of the pad's FATO (14 CFR 77.23(d)(2): a civil heliport's approach
                                    #   surface, 8:1 for 4,000 ft; FAA AC 150/5390-2C: the VFR approach/departure
                                    #   surface, 8:1 from the FATO edge); beyond it, at or above its top
  fato_radius_m: 15.0               # radius of the final approach and take-off area about the pad (assumption);
                                    #   surface_slope at least 2 (config.MIN_SURFACE_SLOPE)
  sector_half_width_rad: 0.5236     # 30 deg: a pad that publishes a bearing (PadSettings.bearing_rad) is left and
                                    #   reached within this of it, out to surface_extent_m (assumption: a
                                    #   planning corridor for a curved path; FAA AC 150/5390-2C describes
                                    #   the approach/departure paths, ICAO Annex 14 Vol II's approach surface
                                    #   diverges only 10-15 % per side, ~6-9 deg)
battery:                            # battery.py; the paper gives no battery: ALL ASSUMPTIONS
  usable_capacity_kWh: 150.0        # usable energy at full charge (assumption for a 2940 kg quadrotor)
  initial_soc: 1.0                  # state of charge at departure (0-1)
  reserve_policy: best_endurance_minutes   # best_endurance_minutes | hover_minutes | energy_fraction
  reserve_minutes: 20.0             # minutes of flight at best-endurance (or hover) power (cf. 14 CFR 91.151 day VFR: 30 min airplanes, 20 min rotorcraft 91.151(b))
  reserve_fraction: 0.2             # energy_fraction: reserve = this fraction of the usable energy
arrival:                            # required times of arrival (planner.py) and the arrival curve (arrival.py)
  time_weight: 100.0                # weight of t_f / t_ref in the fastest plan's objective (the earliest arrival;
                                    #   the energy term is ~2, so the time dominates and P_max / V_max bind)
  min_ground_speed_mps: 2.0         # the latest arrival: min_airspeed_mps, or into a stronger wind the airspeed
                                    #   that still makes this much ground speed
  exact_within_s: 1.0               # an exact arrival time (no window) is met within this, either side
  curve_points: 9                   # arrival-window: arrival times across [earliest, latest]
  battery_bisections: 6             # the battery-bound latest arrival: bisections of the arrival time
ensemble:                           # an ensemble forecast (odds.py, reflight.py): planned in one field, flown in every member
  nominal: mean                     # the field planned in: mean (of the members) | control | a member index, quoted ("3")
  risk: p95                         # the battery verdict on: mean | p95 (the 95 % value at risk over the members) | worst
  plan: nominal                     # nominal (plan in the nominal field) | robust (plan in the mean and in every member,
                                    #   fly each in every member, keep the one of lowest risk: N + 1 solves)
  track_subdivisions: 4             # the cruise flown in this many steps per interval of the plan's samples (the
                                    #   plan re-flown in its own field: within 1e-5 of its energy at 4; measured)
  time_tolerance_s: 1.0e-3          # a multi-epoch field: the times at the samples iterated to this (s)
  max_power_excess: 0.01            # a member needing more than P_max (1 + this) somewhere cannot fly the plan
