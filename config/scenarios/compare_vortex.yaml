# Model comparison (docs/compare.md): a small (submesoscale) Lamb-Oseen vortex with a vertical
# axis that the glider passes near: core radius 150 m, peak azimuthal speed 0.2 m/s at 168 m,
# vorticity 4.2e-3 1/s on the axis, counter-clockwise seen from above.
description: model comparison, vortex passed near, steady 25 deg dive heading north
vehicle: config/glider.yaml
flow: {type: vortex, center: [200.0, -100.0], circulation: 300.0, core_radius: 150.0}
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
