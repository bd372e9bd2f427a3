# Parameters of the ROS nodes (ros2 run ... --ros-args --params-file config/planner_node.yaml; the launch file
# passes it to all three). Each value is validated on set; a rejected value names the reason.
# The core's own settings (mesh, IPOPT, limits) are in planner.yaml and aircraft.yaml.
wind_optimal_planner:
  ros__parameters:
    mode: wind_optimal          # wind_optimal | great_circle
    speed: fixed                # fixed (V_cruise held) | free (airspeed optimised)
    profile: cruise             # cruise (the paper's; pose z unused) | full (vertiport to vertiport; z of the first
                                #   and last mission_request poses = the vertiports' elevations, m MSL)
    default_wind: calm          # calm | dfw | ny | dfw-simulated; used until a wind_field message arrives
    queue_size: 10              # bounded request queue; beyond it: QUEUE_OVERFLOW report
    max_request_age_s: 60.0     # queue wait above this: STALE_REQUEST report (0 = no limit)
    solve_time_limit_s: 30.0    # IPOPT wall-time limit per solve; hitting it: TIMEOUT report
    max_departure_lag_s: 300.0  # departure further in the past than this: DEPARTURE_IN_PAST report (0 = no limit)
    max_state_age_s: 2.0        # aircraft_state / battery_state older than this: rejected; a plan from the state: STATE_UNAVAILABLE (0 = no limit)
    arrival_window_s: 0.0       # the RTA (last mission_request pose's stamp) is met within +- this (0 = exactly, 1 s)
    replan: "off"               # off | on_change (wind_field, airspace, or the aircraft off the plan: re-plan from its state)
    replan_cross_track_m: 150.0 # on_change: farther off the plan's track than this re-plans
    replan_along_track_s: 15.0  # on_change: more than this behind or ahead of the plan re-plans
    replan_min_interval_s: 5.0  # on_change: at most one re-plan per this many seconds
    max_wind_age_s: 3600.0      # plan with an older wind_field: level WARN "stale wind" (0 = no limit)
    max_wind_grid_points: 40401 # a wind_field whose horizontal grid (latitudes x longitudes) is larger is rejected; 201 x 201
    max_wind_cloud_points: 969624 # a wind_field with more points in all (height x width) is rejected unread; 201 x 201 x 24
    planner_config: ""          # the core's planner.yaml ("" = installed config/ or $EVTOL_WIND_PLANNER_CONFIG_DIR)
    aircraft_config: ""         # the core's aircraft.yaml (same default)
    airspace_file: ""           # standing keep-out zones, GeoJSON ("" = none); with the airspace topic's: the union
    pads_file: ""               # profile full: known pads' FATO / surface / bearing, YAML (vertiports.py; "" = none)
    ensemble_nominal: mean      # an ensemble wind_field: the field planned in: mean | control | a member index ("3")
    ensemble_risk: p95          # ... the battery verdict on the members' mean | p95 | worst energy
    ensemble_plan: nominal      # ... nominal (plan in ensemble_nominal) | robust (plan in the mean and every member)
    autostart: true             # configure + activate at start-up (read-only)
great_circle_planner:
  ros__parameters:
    mode: great_circle
    speed: fixed
    profile: cruise
    default_wind: calm
    queue_size: 10
    max_request_age_s: 60.0
    solve_time_limit_s: 30.0
    max_departure_lag_s: 300.0
    max_state_age_s: 2.0
    arrival_window_s: 0.0
    replan: "off"
    replan_cross_track_m: 150.0
    replan_along_track_s: 15.0
    replan_min_interval_s: 5.0
    max_wind_age_s: 3600.0
    max_wind_grid_points: 40401
    max_wind_cloud_points: 969624
    planner_config: ""
    aircraft_config: ""
    airspace_file: ""
    pads_file: ""
    ensemble_nominal: mean
    ensemble_risk: p95
    ensemble_plan: nominal
    autostart: true
wind_field_source:
  ros__parameters:
    field: ny                   # dfw | ny | dfw-simulated | calm | uniform
    grid_spacing_m: 10000.0     # the paper's 10 km grid
    grid_extent_m: 120000.0     # square side; 120 km covers the paper's 30 nm routes around the vertiport
    center_lat_deg: .nan        # NaN: the field's default centre (KEWR for ny, KKEG for dfw, ...)
    center_lon_deg: .nan
    uniform_wind_north_mps: 0.0 # field=uniform only
    uniform_wind_east_mps: 0.0
    altitude_m: 487.68          # cruise altitude, 1600 ft
    valid_time_s: 0.0           # header.stamp of the cloud (0: none)
    point_type: float64         # float64 | float32
