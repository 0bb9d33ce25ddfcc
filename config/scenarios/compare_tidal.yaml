# Model comparison (docs/compare.md): unsteady uniform (M2 tidal) current, config/flows/tidal.yaml:
# 0.05 m/s mean northward plus [0.2, 0.1, 0] m/s amplitude, 12.42 h period.
description: model comparison, tidal current, steady 25 deg dive heading north
vehicle: config/glider.yaml
flow: ../flows/tidal.yaml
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
