# Table 6: the New York headwind route "extended to 50 nm" in the eqs. 26-27 wind. The end points as
# printed are 70.0 nm apart, not 50: kept as printed (evtol_wind_planner/paper.py).
name: ny-headwind-50nm
title: "New York headwind route extended (Table 6, eqs. 26-27)"
wind:
  paper: ny
routes:
  - paper_routes: ny-headwind-50nm   # Table 6's route and results (evtol_wind_planner/paper.py)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
