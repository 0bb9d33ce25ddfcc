# The default mission (a closed-loop 2-cycle 5-100 m saw-tooth at 25 deg in a sheared current) in a
# stratified TEOS-10 column (config/water/stratified.csv) with a compressible Slocum-like hull:
#   glider-sim run config/scenarios/stratified.yaml --out stratified.csv
description: the default mission in a stratified column with a compressible hull (README, real ocean)
vehicle: config/glider.yaml
vehicle_overrides: {hull_compressibility: 5.0e-10}
water: {type: profile, file: ../water/stratified.csv}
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
estimator: {measurements_per_update: 5}
