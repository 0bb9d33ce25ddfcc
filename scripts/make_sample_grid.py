#!/usr/bin/env python3
"""Write the sample ocean-model file config/flows/eddy_grid.nc, CF NetCDF (deterministic, no randomness).

Laid out as a CMEMS download (uo, vo, thetao, so on time, depth, latitude, longitude), about the origin
43.0 N, 7.5 E (the Ligurian Sea), a synthetic mesoscale-eddy-like field over 10 km x 10 km x 200 m and one
day from 2026-01-01T00:00:00Z, NED, SI:

- a cyclonic Gaussian eddy (counter-clockwise seen from above): azimuthal speed
  U_e (r/L) exp((1 - r^2/L^2) / 2), peaking at U_e = 0.3 m/s at r = L = 2 km,
  decaying with depth as exp(-zeta / H), H = 100 m; its centre drifts west at 2 cm/s;
- a background current [U_0 - S zeta, 0.05, 0] m/s with vertical shear S = 5e-4 1/s
  (northward 0.15 m/s at the surface, 0.05 m/s at 200 m).

No vertical velocity (wo = 0). A stratified water column, the same everywhere: potential temperature
12.5 - 7.5 tanh((zeta - 60 m) / 20 m) deg C (20 deg C over 5 deg C, a thermocline at 60 m) and practical
salinity 34.9 - 0.1 tanh((zeta - 60 m) / 20 m) (35.0 over 34.8).

Grid: xi, eta every 500 m in [-5, 5] km, zeta every 20 m in [0, 200] m, t every 6 h in [0, 24] h.
Usage: make_sample_grid.py [--out FILE].
"""
import argparse
from pathlib import Path

import numpy as np

from glider_sim.oceandata import write_netcdf

U_E = 0.3          # peak eddy speed, m/s
L = 2000.0         # eddy radius (of the peak speed), m
H = 100.0          # e-folding depth of the eddy, m
DRIFT = 0.02       # westward drift of the eddy centre, m/s
ETA_C0 = 864.0     # eddy centre east of the origin at t = 0, m (crosses it at noon)
U_0 = 0.15         # background northward current at the surface, m/s
S = 5e-4           # background shear dU/dzeta, 1/s
V_0 = 0.05         # background eastward current, m/s
ORIGIN = (43.0, 7.5)               # deg N, deg E of xi = eta = 0
TIME_ORIGIN = "2026-01-01T00:00:00"  # UTC of t = 0
Z_C, D_Z = 60.0, 20.0              # thermocline depth and half-thickness, m


def eddy_grid() -> dict[str, np.ndarray]:
    """The fields on the model's grid: axes xi, eta, zeta (m, NED), t (s), V (nt, nxi, neta, nzeta, 3) NED m/s,
    temperature (deg C) and salinity (nt, nxi, neta, nzeta)."""
    xi = np.linspace(-5000.0, 5000.0, 21)
    eta = np.linspace(-5000.0, 5000.0, 21)
    zeta = np.linspace(0.0, 200.0, 11)
    t = np.linspace(0.0, 86400.0, 5)
    T, XI, ETA, ZETA = np.meshgrid(t, xi, eta, zeta, indexing="ij")
    dxi = XI
    deta = ETA - (ETA_C0 - DRIFT * T)
    r2 = dxi**2 + deta**2
    # u_theta / r, so that [deta, -dxi] * it turns counter-clockwise seen from above
    f = (U_E / L) * np.exp((1.0 - r2 / L**2) / 2.0) * np.exp(-ZETA / H)
    V = np.zeros(T.shape + (3,))
    V[..., 0] = U_0 - S * ZETA + f * deta
    V[..., 1] = V_0 - f * dxi
    front = np.tanh((ZETA - Z_C) / D_Z)
    return {"xi": xi, "eta": eta, "zeta": zeta, "t": t, "V": V,
            "temperature": 12.5 - 7.5 * front, "salinity": 34.9 - 0.1 * front}


def main() -> None:
    default = Path(__file__).resolve().parent.parent / "config" / "flows" / "eddy_grid.nc"
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=default, help=f"output file (default {default})")
    out = parser.parse_args().out
    write_netcdf(out, **eddy_grid(), origin=ORIGIN, time_origin=TIME_ORIGIN,
                 attrs={"title": "glider_sim sample: a synthetic eddy in a sheared current, stratified",
                        "source": "scripts/make_sample_grid.py"})
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
