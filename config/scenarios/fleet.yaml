# Three gliders in one flow, on one clock (docs/ros.md, "Fleets"): `bringup fleet` or
# `ros2 launch glider_sim fleet.launch.py`. The shared keys are the default scenario's sheared current,
# time grid and estimator settings; each vehicle has its own namespace, start and mission.
description: three gliders, 500 m apart, saw-tooth missions to 60, 100 and 40 m in a vertically sheared current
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
duration: 2400
dt: 0.1
output_rate: 1.0
control_rate: 1.0
seed: 0
estimator: {measurements_per_update: 5}
vehicles:
  - namespace: /glider1
    mission: {dive_depth: 60}
  - namespace: /glider2
    initial:
      position: [500.0, 0.0, 1.0]
      euler_deg: [0.0, -20.0, 90.0]
      velocity: [0.3, 0.0, 0.0]
      velocity_frame: relative_to_flow
      actuators: {r_px: 0.0103, mu: 0.0, m_b: 1.25}
    mission: {heading_deg: 90}
    seed: 1
  - namespace: /glider3
    initial:
      position: [0.0, 500.0, 1.0]
      euler_deg: [0.0, -20.0, 180.0]
      velocity: [0.3, 0.0, 0.0]
      velocity_frame: relative_to_flow
      actuators: {r_px: 0.0103, mu: 0.0, m_b: 1.25}
    mission: {heading_deg: 180, dive_depth: 40, glide_angle_deg: 30}
    seed: 2
