# Open-loop wings-level dive from rest-like conditions at the MODEL.md section 8 trim (25 deg, +0.25 kg):
# the glide settles on its own (the vehicle is open-loop stable).
description: open-loop steady dive at the 25 deg trim set-points, still water
vehicle: config/glider.yaml
flow: {type: uniform, V: [0.0, 0.0, 0.0]}
initial:
  position: [0.0, 0.0, 0.0]
  euler_deg: [0.0, -15.0, 0.0]
  velocity: [0.3, 0.0, 0.0]
  velocity_frame: relative_to_flow
  actuators: {r_px: 0.0103, mu: 0.0, m_b: 1.25}
actuators: {mode: hold}
duration: 600
dt: 0.1
output_rate: 1.0
seed: 0
