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

from glider_sim.frames import quat_multiply, quat_to_rotvec, rotvec_to_quat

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
        out[..., 4:] += dx[..., 3:]
        out[..., self.q] = quat_multiply(x[..., self.q], rotvec_to_quat(dx[..., self.t_att]))
        return out

    def diff(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a [-] b: the body rotation vector from b's attitude to a's, the rest subtracted (batched)."""
        dq = quat_multiply(b[..., self.q] * np.array([1.0, -1.0, -1.0, -1.0]), a[..., self.q])
        return np.concatenate((quat_to_rotvec(dq), a[..., 4:] - b[..., 4:]), axis=-1)


def _shift(s: slice) -> slice:
    return slice(s.start + 1, s.stop + 1)
