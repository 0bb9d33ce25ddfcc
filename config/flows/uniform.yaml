# Steady uniform current, NED m/s: 0.2 m/s towards the north-east.
type: uniform
V: [0.1414, 0.1414, 0.0]
