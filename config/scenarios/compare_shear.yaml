# Model comparison (docs/compare.md): steady vertical shear, V = V0 + G X (NED): a northward
# current of 0.1 m/s at the surface growing by 0.002 1/s with depth (0.5 m/s at 200 m).
# Inline (not ../flows/shear.yaml) so that a sweep can vary G (config/sweeps/default.yaml).
description: model comparison, vertical shear, steady 25 deg dive heading north
vehicle: config/glider.yaml
flow:
  type: linear
  V0: [0.1, 0.0, 0.0]
  G: [[0.0, 0.0, 0.002],
      [0.0, 0.0, 0.0],
      [0.0, 0.0, 0.0]]
initial:
  position: [0.0, 0.0, 0.0]
  euler_deg: [0.0, -21.53164, 0.0]
  velocity: [0.372018, 0.0, 0.022911]     # the trim's flow-relative velocity, FRD
  velocity_frame: relative_to_flow
  actuators: {r_px: 0.0103, mu: 0.0, m_b: 1.25}
actuators: {mode: hold}
duration: 1200
dt: 0.2
output_rate: 0.5
seed: 0
zero_noise: true
