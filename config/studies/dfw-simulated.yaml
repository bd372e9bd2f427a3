# Table 7: a simulated DFW field whose north component turns from +15 m/s at KKEG to -15 m/s at the
# destination: eqs. 28-29, W_N = -1736.68*lon - 2931.03 (lon in rad), W_E = 15 m/s. The route as printed
# is 49.9 nm, not the 30 nm of the text (evtol_wind_planner/paper.py).
name: dfw-simulated
title: "Simulated wind with varying direction (Table 7, eqs. 28-29)"
wind:
  paper: dfw-simulated
routes:
  - paper_routes: dfw-simulated      # Table 7's route and results (evtol_wind_planner/paper.py)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
