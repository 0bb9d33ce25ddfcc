"""The depth-averaged current: GPS fixes around each dive against the dead-reckoned flow-relative track."""
from __future__ import annotations

import numpy as np


class DepthAveragedCurrent:
    """Current from GPS fixes around each dive and the dead-reckoned flow-relative track (NED, m/s).

    Between the last fix before a dive (t1) and the first after it (t2):
    ``X2 - X1 = DR + U_avg T``, with DR the integral of the flow-relative
    velocity ``R v_r`` and ``T = t2 - t1``, so the current averaged over the cycle
    is ``U_avg = (X2 - X1 - DR) / T`` (horizontal). With the shear ``S = dU_h/dz``
    the current at depth z is ``U_avg + S (z - z_mean)``, z_mean the mean depth
    of the cycle. Variance: ``(2 sigma_gps^2 + sigma_DR^2) / T^2`` per axis, with
    sigma_DR summed as if the velocity errors were fully correlated (conservative).
    """

    def __init__(self, gps_noise: float, gps_gap: float, prior_std: float):
        self.gps_noise, self.gps_gap, self.prior_std = gps_noise, gps_gap, prior_std
        self.dr = np.zeros(2)          # dead-reckoned flow-relative displacement, m
        self.dr_std = 0.0              # its standard deviation (fully correlated sum), m
        self.depth_integral = 0.0      # integral of depth over time, m s
        self.last_fix = None           # (t, position (2), dr, dr_std, depth_integral)
        self.u_avg = None              # (U_avg (2), variance per axis, z_mean)
        self.cycles = 0

    def advance(self, dt: float, v_h: np.ndarray, v_h_std: float, depth: float) -> None:
        """Integrate over dt (s) the horizontal flow-relative velocity (NED, m/s) and the depth."""
        self.dr = self.dr + v_h * dt
        self.dr_std += v_h_std * dt
        self.depth_integral += depth * dt

    def fix(self, t: float, position: np.ndarray) -> None:
        """A GPS fix (north, east) m at time t; closes a cycle if the previous fix is older than gps_gap."""
        if self.last_fix is not None and t - self.last_fix[0] > self.gps_gap:
            t1, x1, dr1, dr_std1, z_int1 = self.last_fix
            T = t - t1
            u_avg = (position - x1 - (self.dr - dr1)) / T
            var = (2.0 * self.gps_noise ** 2 + (self.dr_std - dr_std1) ** 2) / T ** 2
            self.u_avg = (u_avg, var, (self.depth_integral - z_int1) / T)
            self.cycles += 1
        self.last_fix = (t, np.asarray(position, dtype=float), self.dr.copy(), self.dr_std, self.depth_integral)

    def break_cycle(self) -> None:
        """Forget the last fix: the track has a hole (a time jump), so no cycle closes across it."""
        self.last_fix = None

    def current_at(self, depth: float, shear: np.ndarray, shear_cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Current (3,) NED m/s at ``depth`` and its covariance, from the shear [dU/dz, dV/dz] (1/s)."""
        V = np.zeros(3)
        cov = self.prior_std ** 2 * np.eye(3)
        if self.u_avg is not None:
            u_avg, var, z_mean = self.u_avg
            dz = depth - z_mean
            V[:2] = u_avg + shear * dz
            cov[:2, :2] = var * np.eye(2) + dz ** 2 * shear_cov
        return V, cov
