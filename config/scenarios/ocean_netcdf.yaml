# The default mission (a closed-loop 2-cycle 5-100 m saw-tooth at 25 deg) in an ocean model's currents and
# water column from one CF NetCDF file (the sample config/flows/eddy_grid.nc: an eddy in a sheared current
# over a stratified column; scripts/make_sample_grid.py). Point both at a CMEMS or HYCOM download the same
# way (README, real ocean):
#   glider-sim run config/scenarios/ocean_netcdf.yaml --out ocean.csv
description: the default mission in NetCDF currents and a NetCDF water column, compressible hull
vehicle: config/glider.yaml
vehicle_overrides: {hull_compressibility: 5.0e-10}
flow: ../flows/eddy_grid.yaml
water: {type: netcdf, file: ../flows/eddy_grid.nc, origin: [43.0, 7.5]}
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
