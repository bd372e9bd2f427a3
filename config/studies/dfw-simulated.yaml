# Table 7: a simulated DFW field whose north component turns from +15 m/s at KKEG to -15 m/s at the
# destination: eqs. 28-29, W_N = -1736.68*lon - 2931.03 (lon in rad), W_E = 15 m/s. The route as printed,
# (32.901767, -97.193954) -> (32.897850, -96.204208), is 49.9 nm, not the 30 nm of the text.
name: dfw-simulated
title: "Simulated wind with varying direction (Table 7, eqs. 28-29)"
wind:
  paper: dfw-simulated
routes:
  - name: dfw-simulated
    scenario: varying
    origin: [32.901767, -97.193954]
    destination: [32.897850, -96.204208]
    paper: {wind_optimal: [220.54, 1413.76], great_circle: [223.12, 1430.02]}   # (energy MJ, duration s)
modes: [wind_optimal, great_circle]
speeds: [fixed, free]
