# Sweep: vortex strength x glide speed (config/scenarios/compare_vortex.yaml, circulation scaled).
#   glider-sim sweep config/sweeps/vortex.yaml --out sweep_vortex.csv
description: model differences against vortex circulation and glide speed
scenario: ../scenarios/compare_vortex.yaml
start_at_trim: true
set: {duration: 900, output_rate: 0.2}
grid:
  flow.circulation: [75.0, 150.0, 300.0]
  initial.actuators.m_b: [1.05, 1.1, 1.25]
