# Default sweep (docs/compare.md): vertical shear strength x glide speed. The ballast set-point
# m_b sets the speed (r_px held at 10.3 mm): 1.05 kg -> 0.148 m/s, 1.1 kg -> 0.217 m/s,
# 1.25 kg -> 0.373 m/s (glides of 21-25 deg). 9 rows of 900 s; about a minute on 2 cores.
#   glider-sim sweep config/sweeps/default.yaml --out sweep.csv
description: model differences against shear strength and glide speed
scenario: ../scenarios/compare_shear.yaml
start_at_trim: true
set: {duration: 900, output_rate: 0.2}
grid:
  flow.G.0.2: [0.0005, 0.001, 0.002]
  initial.actuators.m_b: [1.05, 1.1, 1.25]
