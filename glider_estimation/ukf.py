"""A generic unscented Kalman filter: scaled sigma points, additive noise, states on a manifold.

The state ``x`` may live on a manifold (a unit quaternion, an angle): the
filter only needs ``add(x, dx)`` (x "plus" a tangent vector, ``x [+] dx``) and
``diff(a, b)`` (the tangent vector from b to a, ``a [-] b``), both batched over
a leading axis. ``P`` is the covariance of the n-dimensional tangent error.
Measurements may be angles: ``z_diff`` makes their residuals wrap-aware.

Sigma points (Julier's scaled set, as in filterpy and Van der Merwe's thesis):

    lambda = alpha^2 (n + kappa) - n
    X_0 = x,  X_(+-i) = x [+] (+-) column i of chol((n + lambda) P)
    Wm_0 = lambda / (n + lambda),  Wc_0 = Wm_0 + 1 - alpha^2 + beta,  W_i = 1 / (2 (n + lambda))

The model is called ONCE per step with all 2n+1 sigma points stacked, so a
vectorised (numba) model propagates them in one batch. The measurement update
uses the Joseph form with the statistically linearised ``H = Pxz^T P^-1``:

    P+ = (I - K H) P (I - K H)^T + K R_eff K^T,   R_eff = S - H P H^T

which equals the textbook ``P - K S K^T`` but is a sum of positive
semi-definite terms, so rounding cannot make it indefinite. ``P`` is
symmetrised after every step, and a covariance that still fails the Cholesky
factorisation, or a non-finite state, raises ``FilterDivergence`` (the caller
resets the filter). ``update(..., gate=g)`` refuses an innovation whose NIS
exceeds g (the caller's chi-square quantile): the state stays as predicted.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg

Add = Callable[[np.ndarray, np.ndarray], np.ndarray]
Diff = Callable[[np.ndarray, np.ndarray], np.ndarray]


class FilterDivergence(ArithmeticError):
    """The covariance is no longer symmetric positive definite, or the state not finite."""


def vector_add(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Euclidean ``x + dx``."""
    return x + dx


def vector_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean ``a - b``."""
    return a - b


def cholesky(P: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of P, or FilterDivergence saying why not."""
    if not np.all(np.isfinite(P)):
        raise FilterDivergence("covariance has non-finite entries")
    try:
        return np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        raise FilterDivergence(f"covariance not positive definite (lowest eigenvalue "
                              f"{np.linalg.eigvalsh(P).min():.3g})") from None


@dataclass(frozen=True)
class Innovation:
    """One measurement update: residual nu = z [-] z_hat, its covariance S and nu^T S^-1 nu (NIS);
    ``accepted`` False when the gate refused it (the state left as predicted)."""

    nu: np.ndarray
    S: np.ndarray
    nis: float
    accepted: bool = True


class UnscentedKalmanFilter:
    """State ``x`` (its own representation), tangent covariance ``P`` (n x n)."""

    def __init__(self, x: np.ndarray, P: np.ndarray, alpha: float = 1.0, beta: float = 2.0,
                 kappa: float = 0.0, add: Add = vector_add, diff: Diff = vector_diff):
        self.x = np.array(x, dtype=float)
        self.P = np.array(P, dtype=float)
        self.add, self.diff = add, diff
        n = self.P.shape[0]
        lam = alpha ** 2 * (n + kappa) - n
        if not n + lam > 0:
            raise ValueError(f"alpha^2 (n + kappa) must be > 0, got alpha={alpha}, kappa={kappa}, n={n}")
        self.gamma = np.sqrt(n + lam)                  # sigma-point spread, in standard deviations
        self.Wm = np.full(2 * n + 1, 0.5 / (n + lam))
        self.Wc = self.Wm.copy()
        self.Wm[0] = lam / (n + lam)
        self.Wc[0] = lam / (n + lam) + 1.0 - alpha ** 2 + beta
        cholesky(self.P)

    @property
    def n(self) -> int:
        return self.P.shape[0]

    def sigma_points(self, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The 2n+1 sigma points of (x, P = L L^T), stacked along axis 0, and their offsets (tangent)."""
        offsets = self.gamma * np.concatenate((np.zeros((1, self.n)), L.T, -L.T))
        return self.add(np.broadcast_to(self.x, (2 * self.n + 1,) + self.x.shape), offsets), offsets

    def _mean(self, points: np.ndarray, add: Add, diff: Diff, iterations: int) -> tuple[np.ndarray, np.ndarray]:
        """Weighted mean of points on the manifold (Gauss-Newton from point 0) and the deviations from it."""
        mean = points[0]
        for _ in range(iterations):
            mean = add(mean, self.Wm @ diff(points, mean))
        return mean, diff(points, mean)

    def predict(self, fx: Callable[[np.ndarray], np.ndarray], Q: np.ndarray, iterations: int = 1) -> None:
        """Time update: x, P <- mean and covariance of fx(sigma points) plus additive noise Q (tangent)."""
        points = fx(self.sigma_points(cholesky(self.P))[0])
        x, dX = self._mean(points, self.add, self.diff, iterations)
        self._set(x, (self.Wc[:, None] * dX).T @ dX + Q)

    def update(self, z: np.ndarray, hx: Callable[[np.ndarray], np.ndarray], R: np.ndarray,
               z_diff: Diff = vector_diff, gate: float = np.inf) -> Innovation:
        """Measurement update with z = hx(x) + noise of covariance R; returns the innovation.

        An innovation whose NIS exceeds ``gate`` (a chi-square quantile of the measurement
        dimension) is refused: x and P stay as predicted and the Innovation says ``accepted=False``."""
        L = cholesky(self.P)
        X, dX = self.sigma_points(L)
        Z = hx(X)
        z_hat, dZ = self._mean(Z, vector_add, z_diff, 1)
        Pzz = (self.Wc[:, None] * dZ).T @ dZ
        Pxz = (self.Wc[:, None] * dX).T @ dZ
        S = Pzz + R
        nu = z_diff(z, z_hat)
        S_factor = (cholesky(S), True)
        nis = float(nu @ scipy.linalg.cho_solve(S_factor, nu))
        if not nis <= gate:
            return Innovation(nu, S, nis, accepted=False)
        K = scipy.linalg.cho_solve(S_factor, Pxz.T).T                  # K = Pxz S^-1
        H = scipy.linalg.cho_solve((L, True), Pxz).T                   # H = Pxz^T P^-1
        R_eff = S - H @ self.P @ H.T
        I_KH = np.eye(self.n) - K @ H
        self._set(self.add(self.x, K @ nu), I_KH @ self.P @ I_KH.T + K @ (0.5 * (R_eff + R_eff.T)) @ K.T)
        return Innovation(nu, S, nis)

    def _set(self, x: np.ndarray, P: np.ndarray) -> None:
        """Accept a new state and covariance (symmetrised) only if the covariance is SPD."""
        if not np.all(np.isfinite(x)):
            raise FilterDivergence("state has non-finite entries")
        P = 0.5 * (P + P.T)
        cholesky(P)
        self.x, self.P = x, P
