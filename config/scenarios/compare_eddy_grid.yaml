# Model comparison (docs/compare.md): the shipped ocean-model file config/flows/eddy_grid.nc
# (scripts/make_sample_grid.py): a cyclonic mesoscale eddy (0.3 m/s at 2 km radius, decaying
# with depth) drifting west, in a sheared background current. The dive stays within the
# grid's 200 m depth (it reaches about 190 m).
description: model comparison, gridded eddy with shear, steady 25 deg dive heading north
vehicle: config/glider.yaml
flow: ../flows/eddy_grid.yaml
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
