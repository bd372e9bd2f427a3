# New York, 24 Jan 2019 10:00 EST (epoch 1548342000): the strongest RAP wind of January 2019, 7-11 AM, at
# 1600 ft MSL (Table 4: W_N 28.35 +- 5.01, W_E 0.54 +- 1.67 m/s), fitted by the plane of eqs. 26-27
# (lat, lon in rad; R^2 0.9764 / 0.9441). Routes: Table 5, 30 nm from KEWR (results only as bars, Fig. 7).
name: ny
title: "New York, linear wind fit (Table 5, eqs. 26-27)"
wind:
  paper: ny
routes:
  - paper_routes: ny         # Table 5's three routes (evtol_wind_planner/paper.py)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
