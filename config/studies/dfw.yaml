# Dallas-Fort Worth, 19 Jan 2019 08:00 CST (epoch 1547906400): the strongest RAP wind of January 2019,
# 7-11 AM, at 1600 ft MSL. Its spatial standard deviations (0.27 / 0.25 m/s, Table 2) are small, so the
# paper models the wind as uniform: eqs. 24-25, W_N = -16.92 m/s, W_E = 10.83 m/s.
# Routes: Table 3, 30 nm from the KKEG vertiport. The paper gives the results only as bars (Fig. 4).
name: dfw
title: "Dallas-Fort Worth, uniform wind (Table 3, eqs. 24-25)"
wind:
  paper: dfw
routes:
  - paper_routes: dfw        # Table 3's three routes (evtol_wind_planner/paper.py)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]     # free: beyond the paper (optimised airspeed)
