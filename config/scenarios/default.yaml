# The default scenario (README main job): a closed-loop saw-tooth mission, 0-100 m at 25 deg, in a
# current with vertical shear (northward current growing 2 mm/s per metre of depth, plus a steady
# eastward drift). `bringup` flies it through the ROS graph; `glider-sim run` flies it headless.
description: closed-loop 2-cycle 5-100 m saw-tooth at 25 deg in a vertically sheared current
vehicle: config/glider.yaml
flow:
  type: linear
  V0: [0.05, 0.10, 0.0]                    # m/s NED at the surface
  G: [[0, 0, 0.002], [0, 0, 0], [0, 0, 0]] # dV_north/d(depth) = 0.002 1/s
initial:
  position: [0.0, 0.0, 1.0]
  euler_deg: [0.0, -20.0, 0.0]
  velocity: [0.3, 0.0, 0.0]
  velocity_frame: relative_to_flow
  actuators: {r_px: 0.0103, mu: 0.0, m_b: 1.25}
actuators: {mode: controller}
mission: {glide_angle_deg: 25, speed: 0.35, heading_deg: 0, dive_depth: 100, climb_depth: 5, cycles: 2}
duration: 3600
dt: 0.1
output_rate: 1.0
control_rate: 1.0
seed: 0
# The filter takes 5 measurements (10 Hz) per update, averaged: a fifth of the cost of one update per
# measurement, and within one standard deviation of it (0.6 measured; docs/estimator.md, "Rates and cost").
estimator: {measurements_per_update: 5}
