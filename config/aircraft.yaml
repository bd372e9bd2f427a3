# The quadrotor of Pradeep et al., "Wind-Optimal Trajectories for Multirotor eVTOL Aircraft on UAM
# Missions" (NASA), Table 1, plus the drag area of eq. 7 and the cruise altitude of Section II.
# Every key carries its unit in its name; SI throughout.
cruise_airspeed_mps: 50.41          # V_cruise, Table 1 (best-range speed, 98 kt)
rotor_radius_m: 4.0                 # R, Table 1
rotor_disk_area_m2: 50.26           # A_rotor = pi R^2 per rotor, Table 1
mass_kg: 2940.0                     # m, Table 1
rotor_count: 4                      # quadrotor, eqs. 5-6
solidity: 0.055                     # sigma, thrust-weighted solidity, Table 1
mean_blade_drag_coefficient: 0.0089 # C_d mean, Table 1
profile_power_factor: 0.97          # F_P, Table 1 (held constant, Section III.F)
induced_power_factor: 1.75          # kappa, Table 1 / eq. 11
rotor_speed_radps: 30.12            # Omega, Table 1
max_power_W: 494250.0               # P_max = 494.25 kW, Table 1 / eq. 19
drag_area_m2: 1.1984                # D = 1.1984 q, eq. 7 (equivalent flat-plate area f = D/q)
cruise_altitude_m: 487.68           # 1600 ft MSL (1600 x 0.3048 m), Section II
