# Lamb-Oseen vortex with a vertical axis through center = [xi, eta] (m, NED).
# circulation > 0 (m^2/s) turns counter-clockwise seen from above; peak azimuthal
# speed 0.638 circulation / (2 pi core_radius) = 0.25 m/s at r = 1.12 core_radius (840 m).
type: vortex
center: [0.0, 500.0]
circulation: 1850.0
core_radius: 750.0
