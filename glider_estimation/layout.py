"""The filter's state on its manifold: where each block sits, and ``x [+] dx``, ``a [-] b``.

Tangent (covariance) coordinates, NED/FRD, SI, in this order:

    attitude error (3)   body rotation vector, rad (the state itself holds the unit quaternion q, NED <- FRD)
    omega (3)            angular rate, body, rad/s
    v_r (3)              flow-relative velocity, body, m/s (M4)
    depth (1)            zeta, m
    V_c (3)              flow at the vehicle, NED m/s (only for flow models with local_flow)
    theta (k)            flow parameters (flow_models), random walk
    nuisance             pitch_bias (rad), mu_offset (rad), net_mass_error (kg), each optional

The state vector is one longer than the tangent vector (4 quaternion entries for 3 attitude errors),
so every block after the attitude sits one place later in x than in the tangent.
"""
from __future__ import annotations

import numpy as np

from glider_sim.jit import njit

from .flow_models import FlowModel


class Layout:
    """Indices of the filter state: ``t_*`` index the tangent vector, the plain names the state vector."""

    def __init__(self, flow_model: FlowModel, nuisance: tuple[str, ...]):
        self.flow_model, self.nuisance = flow_model, nuisance
        self.t_att, self.t_omega, self.t_v_r, self.t_depth = slice(0, 3), slice(3, 6), slice(6, 9), 9
        k = 10
        self.t_V_c = slice(k, k + 3 if flow_model.local_flow else k)
        k = self.t_V_c.stop
        self.t_theta = slice(k, k + flow_model.n_params)
        k = self.t_theta.stop
        self.t_nuisance = {name: k + i for i, name in enumerate(nuisance)}
        self.n = k + len(nuisance)
        self.q = slice(0, 4)
        self.omega, self.v_r, self.depth = _shift(self.t_omega), _shift(self.t_v_r), self.t_depth + 1
        self.V_c, self.theta = _shift(self.t_V_c), _shift(self.t_theta)
        self.i_nuisance = {name: i + 1 for name, i in self.t_nuisance.items()}

    def nuisance_of(self, X: np.ndarray, name: str) -> np.ndarray:
        """Column ``name`` of the state(s) X, or zeros when that nuisance parameter is not estimated."""
        return X[..., self.i_nuisance[name]] if name in self.i_nuisance else np.zeros(X.shape[:-1])

    def add(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """x [+] dx: the quaternion times exp(body rotation vector), the rest added (batched)."""
        out = np.array(np.broadcast_to(x, np.broadcast_shapes(x.shape, dx.shape[:-1] + x.shape[-1:])))
        _add(out.reshape(-1, out.shape[-1]), _rows(dx, out.shape[:-1]))
        return out

    def diff(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a [-] b: the body rotation vector from b's attitude to a's, the rest subtracted (batched)."""
        shape = np.broadcast_shapes(a.shape, b.shape)
        out = np.empty(shape[:-1] + (self.n,))
        _diff(_rows(a, shape[:-1]), _rows(b, shape[:-1]), out.reshape(-1, self.n))
        return out


def _rows(a: np.ndarray, batch: tuple) -> np.ndarray:
    """a broadcast to the batch shape, as rows (M, a.shape[-1])."""
    return np.broadcast_to(a, batch + a.shape[-1:]).reshape(-1, a.shape[-1])


# Compiled, row by row (the sigma points of a filter step are a few dozen rows: NumPy's overhead on them would
# cost more than the arithmetic). The quaternion algebra of glider_sim.frames: rotvec_to_quat, quat_multiply,
# quat_to_rotvec.

@njit
def _add(x, dx):
    """x[i] [+] dx[i] in place: q (x) exp(rotation vector), the rest added."""
    for i in range(x.shape[0]):
        r0, r1, r2 = dx[i, 0], dx[i, 1], dx[i, 2]
        angle = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        half = 0.5 * angle
        sinc = np.sin(half) / max(angle, 1e-300) if angle > 1e-12 else 0.5 - angle ** 2 / 48.0
        ew, ex, ey, ez = np.cos(half), sinc * r0, sinc * r1, sinc * r2    # exp(r)
        qw, qx, qy, qz = x[i, 0], x[i, 1], x[i, 2], x[i, 3]
        x[i, 0] = qw * ew - qx * ex - qy * ey - qz * ez
        x[i, 1] = qw * ex + qx * ew + qy * ez - qz * ey
        x[i, 2] = qw * ey - qx * ez + qy * ew + qz * ex
        x[i, 3] = qw * ez + qx * ey - qy * ex + qz * ew
        for j in range(4, x.shape[1]):
            x[i, j] += dx[i, j - 1]


@njit
def _diff(a, b, out):
    """out[i] = a[i] [-] b[i]: the rotation vector of conj(q_b) (x) q_a (the short way round), the rest subtracted."""
    for i in range(a.shape[0]):
        cw, cx, cy, cz = b[i, 0], -b[i, 1], -b[i, 2], -b[i, 3]            # conj(q_b)
        qw, qx, qy, qz = a[i, 0], a[i, 1], a[i, 2], a[i, 3]
        w = cw * qw - cx * qx - cy * qy - cz * qz
        v0 = cw * qx + cx * qw + cy * qz - cz * qy
        v1 = cw * qy - cx * qz + cy * qw + cz * qx
        v2 = cw * qz + cx * qy - cy * qx + cz * qw
        if w < 0.0:
            w, v0, v1, v2 = -w, -v0, -v1, -v2
        s = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        factor = 2.0 * np.arctan2(s, w) / max(s, 1e-300) if s > 1e-12 else 2.0 / w
        out[i, 0], out[i, 1], out[i, 2] = factor * v0, factor * v1, factor * v2
        for j in range(4, a.shape[1]):
            out[i, j - 1] = a[i, j] - b[i, j]


def _shift(s: slice) -> slice:
    return slice(s.start + 1, s.stop + 1)
