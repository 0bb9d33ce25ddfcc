# Uniform tidal current, NED m/s: V = V_mean + V_amp sin(2 pi t / period + phase).
# M2 period (12.42 h) in s, phase in rad.
type: tidal
V_mean: [0.05, 0.0, 0.0]
V_amp: [0.2, 0.1, 0.0]
period: 44712.0
phase: 0.0
