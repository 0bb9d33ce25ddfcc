"""The filter's process and measurement models, batched over the sigma points (NED/FRD, SI).

Process model: ``glider_sim.model`` (M1-M16, the equations the simulator integrates), stepped by
``glider_sim.integrate.rk4_step`` from one filter time to the next, in a frame moving with the water
at the vehicle at the start of the interval: the flow over it is ``V_f = V_c + G (X - X_0)``, so the
relative dynamics see the gradient exactly (flow_models says why the horizontal current itself drops
out). The moving mass, ballast and rudder are known inputs, the measured track (ActuatorTrack) evaluated at
every RK4 stage's time, with ``mu = mu_measured - mu_offset`` and ``m_b = m_b_measured + net_mass_error``;
the water column (density, pressure, temperature) is the believed one at the sigma point's depth.

Measurement model: ``[roll, pitch + pitch_bias, yaw]`` (ZYX Euler angles, rad: the AHRS noise is on
these angles), ``omega`` (rad/s), ``zeta`` (depth, m); residuals wrap-aware on the angles.
"""
from __future__ import annotations

import numpy as np

from glider_sim import model
from glider_sim.flow import FlowSample
from glider_sim.frames import quat_to_euler, quat_to_rot, wrap
from glider_sim.integrate import rk4_step
from glider_sim.params import GliderParams
from glider_sim.water import Water

from .actuator_track import ActuatorTrack
from .layout import Layout

N_MEAS = 7                                                 # roll, pitch, yaw, omega (3), depth


def _to_body(q: np.ndarray, V: np.ndarray) -> np.ndarray:
    """R^T V for attitudes q (N, 4) and NED vectors V (N, 3): body components (N, 3)."""
    return np.einsum("nji,nj->ni", quat_to_rot(q), V)


def propagate(sigmas: np.ndarray, track: ActuatorTrack, t0: float, t1: float, n_steps: int, layout: Layout,
              p: GliderParams, water: Water) -> np.ndarray:
    """Filter states ``sigmas`` (N, n+1) advanced from t0 to t1 (s) through glider_sim.model in n_steps
    RK4 steps, the moving mass and ballast following the measured track (mu offset, net-mass error applied)."""
    N = sigmas.shape[0]
    fm = layout.flow_model
    q = sigmas[:, layout.q]
    V_c = sigmas[:, layout.V_c] if fm.local_flow else np.zeros((N, 3))
    G = fm.gradient(sigmas[:, layout.theta])
    mu_offset, net_mass_error = layout.nuisance_of(sigmas, "mu_offset"), layout.nuisance_of(sigmas, "net_mass_error")
    x = np.zeros((N, model.N_STATE))
    x[:, 2] = sigmas[:, layout.depth]                                         # X = (0, 0, zeta)
    x[:, model.QUAT] = q
    x[:, model.VEL] = sigmas[:, layout.v_r] + _to_body(q, V_c)              # v = v_r + R^T V_f (M4)
    x[:, model.OMEGA] = sigmas[:, layout.omega]
    X0 = x[:, model.POS].copy()
    dV_f_dt = np.zeros((N, 3))                                               # steady over the interval

    def V_f(X: np.ndarray) -> np.ndarray:
        """The linear flow about X0 (NED, m/s) at positions X (N, 3)."""
        return V_c + np.einsum("nij,nj->ni", G, X - X0)

    h = (t1 - t0) / n_steps
    # the track at every stage time t0 + h k / 2 (k = 0 .. 2 n_steps), in one batch; the end of one step
    # and the start of the next share an entry, so both see the same side of a read-out time, where the
    # track's acceleration jumps
    stages = track.at(t0 + h * np.arange(0.0, n_steps + 0.25, 0.5))

    def xdot(t: float, x: np.ndarray) -> np.ndarray:
        """The model derivative at stage time t (s), the actuator coordinates of x the track's at t."""
        k = round(2.0 * (t - t0) / h)
        position, rate, u = (a[k] for a in stages)
        x = x.copy()                                   # rk4_step's own state: left as it is
        x[:, model.R_PX], x[:, model.RDOT_PX] = position[0], rate[0]
        x[:, model.MU], x[:, model.MUDOT] = position[1] - mu_offset, rate[1]
        x[:, model.M_B] = position[2] + net_mass_error
        x[:, model.DELTA_R] = position[3]
        return model.derivative(x, u, FlowSample(V_f(x[:, model.POS]), dV_f_dt, G), p,
                                model.water_at_vehicle(water, x, p, t))

    for i in range(n_steps):
        x = rk4_step(xdot, t0 + h * i, x, h)
    q1 = x[:, model.QUAT] / np.linalg.norm(x[:, model.QUAT], axis=1, keepdims=True)
    V_f1 = V_f(x[:, model.POS])
    out = sigmas.copy()
    out[:, layout.q] = q1
    out[:, layout.omega] = x[:, model.OMEGA]
    out[:, layout.v_r] = x[:, model.VEL] - _to_body(q1, V_f1)                # M4
    out[:, layout.depth] = x[:, 2]
    if fm.local_flow:
        out[:, layout.V_c] = V_f1
    return out


def measure(sigmas: np.ndarray, layout: Layout) -> np.ndarray:
    """Predicted measurements (N, 7): [roll, pitch + pitch_bias, yaw (rad), omega (rad/s), depth (m)]."""
    euler = quat_to_euler(sigmas[:, layout.q])
    euler[:, 1] += layout.nuisance_of(sigmas, "pitch_bias")
    return np.concatenate((euler, sigmas[:, layout.omega], sigmas[:, layout.depth, None]), axis=1)


def measurement_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Residual a - b of measurement vectors [roll, pitch, yaw, omega, depth], wrap-aware on the angles."""
    d = a - b
    d[..., :3] = wrap(d[..., :3])
    return d
