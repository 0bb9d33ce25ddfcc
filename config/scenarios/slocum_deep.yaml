# A deep Slocum (config/vehicles/slocum_1000m.yaml: oil bladder in the nose, compressible hull, rudder)
# flying two 0-500 m yos east in the stratified TEOS-10 column of config/water/stratified.csv; it turns from
# north to east with its rudder, wings level (README, the real ocean):
#   glider-sim run config/scenarios/slocum_deep.yaml --out slocum.csv
#   bringup config/scenarios/slocum_deep.yaml --out out/slocum
description: a deep Slocum, two 500 m yos heading east in a stratified column, steering with its rudder
vehicle: slocum_1000m
water: {type: profile, file: ../water/stratified.csv}
flow:
  type: linear
  V0: [0.05, 0.10, 0.0]                    # m/s NED at the surface
  G: [[0, 0, 0.0002], [0, 0, 0], [0, 0, 0]]
initial:
  position: [0.0, 0.0, 1.0]
  euler_deg: [0.0, -20.0, 0.0]
  velocity: [0.3, 0.0, 0.0]
  velocity_frame: relative_to_flow
  actuators: {m_b: 0.65}
actuators: {mode: controller}
mission: {glide_angle_deg: 25, speed: 0.3, heading_deg: 90, dive_depth: 500, climb_depth: 10, cycles: 2, max_depth: 900}
duration: 18000
dt: 0.1
output_rate: 0.2
control_rate: 1.0
seed: 0
estimator: {measurements_per_update: 5}
