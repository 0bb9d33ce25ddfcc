# Model comparison (docs/compare.md), sanity check: still water. The full model starts on its
# steady 25 deg dive for the held set-points (MODEL.md section 8: V 0.3727 m/s, alpha 3.524 deg,
# pitch -21.532 deg), so all three models should fly the same straight line.
description: model comparison, still water, steady 25 deg dive heading north
vehicle: config/glider.yaml
flow: {type: uniform, V: [0.0, 0.0, 0.0]}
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
