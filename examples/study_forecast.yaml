# The same kind of study in a real forecast: the NCEP NAM subset beside this file (README.md here), used
# as a gridded field (use: grid) at its one epoch, 2018-09-17 00Z; 2 routes x 2 modes x 2 speeds = 8 plans.
#   evtol-wind-planner study examples/study_forecast.yaml --jobs 2    # writes ./study_example-nam/
name: example-nam
title: "Example: NAM forecast of 2018-09-17 00Z, gridded"
departure: 2018-09-17T00:00:00Z
wind:
  file: nam_awp211_uvgh_1000-850hPa.grib2   # relative to this spec
  use: grid                                 # the field itself (fit: its uniform/linear model)
  epoch: strongest
  region: [39.5, 41.5, -75.5, -73.0]        # lat0, lat1, lon0, lon1 (deg)
routes:
  - {name: kewr-south, origin: [40.703869, -74.176071], destination: [40.203523, -74.176071]}
  - {name: kewr-kteb, origin: [40.703869, -74.176071], destination: [40.850102, -74.060837]}
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
