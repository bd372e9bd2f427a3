# A small study: three New York routes in the linear wind of eqs. 26-27, both trajectory types, both speed
# policies (3 routes x 2 modes x 2 speeds = 12 plans). Format: evtol_wind_planner/studies/spec.py.
#   evtol-wind-planner study examples/study.yaml --jobs 2        # writes ./study_example-ny/
name: example-ny
title: "Example: New York routes in the eqs. 26-27 wind"
wind:
  paper: ny                      # dfw | ny | dfw-simulated | calm; or uniform: / linear: / file: (spec.py)
routes:
  - {name: kewr-south, origin: [40.703869, -74.176071], destination: [40.203523, -74.176071], scenario: headwind}
  - generate: pairs              # both directions between two vertiports
    vertiports: {KEWR: [40.703869, -74.176071], KTEB: [40.850102, -74.060837]}
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
