# Model comparison (docs/compare.md): steady uniform current 0.2 m/s towards the north-east.
# Galilean invariance: each model's track is its still-water track plus V t, so the three
# models must differ exactly as they do in still water.
description: model comparison, uniform steady current, steady 25 deg dive heading north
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
