# Steady vertical shear: V = V0 + G X (NED), northward current growing with depth,
# dV_xi/dzeta = G[0][2] = 0.002 1/s (0.1 m/s at the surface, 0.5 m/s at 200 m).
type: linear
V0: [0.1, 0.0, 0.0]
G: [[0.0, 0.0, 0.002],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0]]
