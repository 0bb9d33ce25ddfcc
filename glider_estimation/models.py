"""The filter's process and measurement models, batched over the sigma points (NED/FRD, SI).

Process model: ``glider_sim.model`` (M1-M16, the equations the simulator integrates), stepped by
classical RK4 (the stages of ``glider_sim.integrate.rk4_step``, all sigma points in one compiled call)
from one filter time to the next, in a frame moving with the water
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
from glider_sim.frames import quat_to_euler, quat_to_rot, wrap
from glider_sim.jit import njit
from glider_sim.model import DELTA_R, M_B, MU, MUDOT, N_AUX, N_STATE, R_PX, RDOT_PX, kernel, stage_water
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
    x = np.zeros((N, model.N_STATE))
    x[:, 2] = sigmas[:, layout.depth]                                         # X = (0, 0, zeta)
    x[:, model.QUAT] = q
    x[:, model.VEL] = sigmas[:, layout.v_r] + _to_body(q, V_c)              # v = v_r + R^T V_f (M4)
    x[:, model.OMEGA] = sigmas[:, layout.omega]
    X0 = x[:, model.POS].copy()
    h = (t1 - t0) / n_steps
    # the track at every stage time t0 + h k / 2 (k = 0 .. 2 n_steps), in one batch; the end of one step
    # and the start of the next share an entry, so both see the same side of a read-out time, where the
    # track's acceleration jumps
    position, rate, u = track.at(t0 + h * np.arange(0.0, n_steps + 0.25, 0.5))
    w = water
    _rk4(x, X0, V_c, G, position, rate, u, layout.nuisance_of(sigmas, "mu_offset"),
         layout.nuisance_of(sigmas, "net_mass_error"), w.t, w.xi, w.eta, w.zeta, w.rho, w.p, w.T, w.g, t0, h,
         model.constants_of(p))
    q1 = x[:, model.QUAT] / np.linalg.norm(x[:, model.QUAT], axis=1, keepdims=True)
    V_f1 = V_c + np.einsum("nij,nj->ni", G, x[:, model.POS] - X0)
    out = sigmas.copy()
    out[:, layout.q] = q1
    out[:, layout.omega] = x[:, model.OMEGA]
    out[:, layout.v_r] = x[:, model.VEL] - _to_body(q1, V_f1)                # M4
    out[:, layout.depth] = x[:, 2]
    if fm.local_flow:
        out[:, layout.V_c] = V_f1
    return out


@njit
def _rk4(x, X0, V_c, G, position, rate, u, mu_offset, net_mass_error, w_t, w_xi, w_eta, w_zeta, w_rho, w_p, w_T,
         g, t0, h, constants):
    """The RK4 steps of h (s) from t0 of the model states x (N, 20), in place, all in one compiled call
    (glider_sim.integrate.rk4_step's stages): each state in the linear flow V_f = V_c + G (X - X0) about its
    start X0, steady over the interval, and in the water table (w_*, water.py) at its CB and its buoyancy
    engine; its actuator coordinates at each stage the track's, rows k = 0 .. 2 n_steps at the stage times
    t0 + h k / 2 (position, rate, input u), mu minus mu_offset and m_b plus net_mass_error."""
    vc = constants[0]
    k = np.empty((4, N_STATE))
    xs, aux, zero = np.empty(N_STATE), np.empty(N_AUX), np.zeros(3)
    V_f, W, W_b, X_b = np.empty(3), np.empty(4), np.empty(4), np.empty(3)
    engine = vc.bladder and w_zeta.shape[0] > 1       # a bladder's buoyancy is taken at its own depth (M15)
    for n in range(x.shape[0]):
        for step in range((position.shape[0] - 1) // 2):
            t = t0 + h * step
            for s in range(4):                          # at t, t + h/2, t + h/2, t + h
                row, c = 2 * step + (s + 1) // 2, h if s == 3 else 0.5 * h
                for j in range(N_STATE):
                    xs[j] = x[n, j] if s == 0 else x[n, j] + c * k[s - 1, j]
                xs[R_PX], xs[RDOT_PX] = position[row, 0], rate[row, 0]
                xs[MU], xs[MUDOT] = position[row, 1] - mu_offset[n], rate[row, 1]
                xs[M_B], xs[DELTA_R] = position[row, 2] + net_mass_error[n], position[row, 3]
                for a in range(3):
                    V_f[a] = V_c[n, a] + (G[n, a, 0] * (xs[0] - X0[n, 0]) + G[n, a, 1] * (xs[1] - X0[n, 1])
                                          + G[n, a, 2] * (xs[2] - X0[n, 2]))
                t_s = t if s == 0 else t + c
                stage_water(w_t, w_xi, w_eta, w_zeta, w_rho, w_p, w_T, g, t_s, xs, engine, vc.r_b, W, W_b, X_b)
                kernel(xs, u[row], V_f, zero, G[n], W, vc, k[s], aux)
            for j in range(N_STATE):
                x[n, j] = x[n, j] + (h / 6.0) * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])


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
