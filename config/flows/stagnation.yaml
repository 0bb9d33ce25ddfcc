# Horizontal stagnation-point flow at the origin: V = [a xi, -a eta, 0], a in 1/s
# (0.1 m/s at 1 km from the origin).
type: stagnation
a: 1.0e-4
