# Table 6: the New York headwind route "extended to 50 nm" in the eqs. 26-27 wind. The end points as
# printed, (41.3661, -74.176071) -> (40.2, -74.176071), are 70.0 nm apart, not 50: kept as printed.
name: ny-headwind-50nm
title: "New York headwind route extended (Table 6, eqs. 26-27)"
wind:
  paper: ny
routes:
  - name: ny-headwind-ext
    scenario: headwind
    origin: [41.3661, -74.176071]
    destination: [40.2, -74.176071]
    paper: {wind_optimal: [629.88, 4037.71], great_circle: [646.45, 4143.9]}   # (energy MJ, duration s)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
