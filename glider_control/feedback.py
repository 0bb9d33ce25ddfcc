"""Linearisation about a trim and LQR gains (MODEL.md sections 5, 6).

The deviation from a trim is the minimal state (14,)

    dx = [dphi, dtheta, dpsi,  du, dv, dw,  dp, dq, dr,  dr_px, dmu, drdot_px, dmudot, dm_b]

(ZYX Euler angle errors, rad, as the 3-parameter attitude perturbation; body
velocity m/s and rate rad/s errors; actuator errors m, rad, m/s, rad/s, kg).
Position is left out (neutrally stable, it never enters the dynamics in still
water) and so is the energy. The heading error ``dpsi`` is measured against
the heading reference; in a steady turn the reference turns with the trim, so
its rate ``psidot`` is subtracted. The input is the actuator set-point
deviation ``dsp = [dr_px, dmu, dm_b]`` acting through the servo
(glider_sim.actuators), which is linear about a trim at rest.
``linearise`` differentiates the plant (model + servo, still water)
numerically by central differences: ``d(dx)/dt = A dx + B dsp``.

The heading is a symmetry (its column of ``A`` is zero): the LQR regulates
the other 13 deviations (``REGULATED``) and an outer loop steers the heading
through the turn-rate reference. ``integral_model`` appends two integral
states, of the pitch error and of the depth-rate error (the depth error), so
model errors leave no steady bias. ``lqr`` is the continuous design
(``solve_continuous_are``), minimising the integral of
``x^T Q x + u^T R u``; ``discrete_lqr`` the design for a control period with
the input held between samples (``solve_discrete_are`` on the zero-order-hold
model), which the controller uses. Weights by Bryson's rule (``bryson``).
About a wings-level trim the longitudinal and lateral motions decouple:
pitch, speed and the integrals act through ``r_px`` and ``m_b``, roll and
sideslip through ``mu``.
"""
from __future__ import annotations


import numpy as np
from scipy.linalg import expm, solve_continuous_are, solve_discrete_are

from glider_sim.flow import UniformFlow
from glider_sim.frames import euler_to_quat, quat_to_rot
from glider_sim.integrate import Plant
from glider_sim.model import M_B, MU, MUDOT, OMEGA, QUAT, R_PX, RDOT_PX, VEL
from glider_sim.params import GliderParams

from .trim import Trim

DEVIATION_NAMES = ("phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                   "r_px", "mu", "rdot_px", "mudot", "m_b")
N_DEV = len(DEVIATION_NAMES)
ATTITUDE, VELOCITY, RATE = slice(0, 3), slice(3, 6), slice(6, 9)
# the deviations the LQR regulates: all but the heading, which an outer loop steers through the
# turn-rate reference (it is a pure integrator: nothing in the dynamics depends on it)
REGULATED = [i for i, name in enumerate(DEVIATION_NAMES) if name != "psi"]
ACTUATOR_STATES = [R_PX, MU, RDOT_PX, MUDOT, M_B]      # model state indices of dx[9:14]
# central-difference steps of dx (rad, m/s, rad/s, m, rad, m/s, rad/s, kg) and of dsp (m, rad, kg)
_STEP_X = np.array([1e-6] * 3 + [1e-6] * 3 + [1e-7] * 3 + [1e-7, 1e-6, 1e-8, 1e-7, 1e-6])
_STEP_U = np.array([1e-7, 1e-6, 1e-6])


def euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """ZYX Euler angle rates [phidot, thetadot, psidot] (N,3) from angles (N,3) and body rates (N,3), rad/s."""
    phi, theta = euler[:, 0], euler[:, 1]
    p, q, r = omega[:, 0], omega[:, 1], omega[:, 2]
    s, c = np.sin(phi), np.cos(phi)
    return np.stack([p + (q * s + r * c) * np.tan(theta), q * c - r * s, (q * s + r * c) / np.cos(theta)], axis=1)


def trim_euler(trim: Trim) -> np.ndarray:
    """[phi, theta, psi = 0] of a trim, rad."""
    return np.array([trim.phi, trim.theta, 0.0])


def states_of(trim: Trim, dx: np.ndarray) -> np.ndarray:
    """Model states (N,20) at deviations dx (N,14) from the trim (heading 0, position 0)."""
    x0 = trim.state()
    x = np.tile(x0, (len(dx), 1))
    euler = trim_euler(trim) + dx[:, ATTITUDE]
    x[:, QUAT] = euler_to_quat(euler[:, 0], euler[:, 1], euler[:, 2])
    x[:, VEL] += dx[:, VELOCITY]
    x[:, OMEGA] += dx[:, RATE]
    x[:, ACTUATOR_STATES] += dx[:, 9:]
    return x


def linearise(params: GliderParams, trim: Trim) -> tuple[np.ndarray, np.ndarray]:
    """(A (14,14), B (14,3)) of the plant about ``trim``, in still water, by central differences."""
    plant = Plant(params, UniformFlow([0.0, 0.0, 0.0]))
    n, m = N_DEV, 3
    perturb = np.zeros((2 * (n + m), n + m))
    steps = np.concatenate((_STEP_X, _STEP_U))
    for j in range(n + m):
        perturb[2 * j, j], perturb[2 * j + 1, j] = steps[j], -steps[j]
    dx, dsp = perturb[:, :n], perturb[:, n:]
    x = states_of(trim, dx)
    xdot = plant.rhs(0.0, x, trim.setpoint[:3] + dsp)
    dxdot = np.empty((len(x), n))
    euler = trim_euler(trim) + dx[:, ATTITUDE]
    dxdot[:, ATTITUDE] = euler_rates(euler, x[:, OMEGA]) - np.array([0.0, 0.0, trim.turn_rate])
    dxdot[:, VELOCITY] = xdot[:, VEL]
    dxdot[:, RATE] = xdot[:, OMEGA]
    dxdot[:, 9:] = xdot[:, ACTUATOR_STATES]
    J = ((dxdot[0::2] - dxdot[1::2]) / (2.0 * steps[:, None])).T
    return J[:, :n], J[:, n:]


def lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """LQR gain K = R^-1 B^T P of d(dx)/dt = A dx + B u, u = -K dx (continuous ARE)."""
    P = solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


def bryson(max_values) -> np.ndarray:
    """Diagonal weight matrix diag(1 / max^2) of the largest acceptable deviations (Bryson's rule)."""
    return np.diag(1.0 / np.asarray(max_values, dtype=float) ** 2)


def discrete_lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, period: float) -> np.ndarray:
    """LQR gain K of d(dx)/dt = A dx + B u sampled every ``period`` s with the input held (zero-order
    hold), u_k = -K dx_k, for the cost integral weights Q, R (approximated as Q period, R period per step)."""
    n, m = B.shape
    M = expm(np.block([[A, B], [np.zeros((m, n + m))]]) * period)
    Ad, Bd = M[:n, :n], M[:n, n:]
    P = solve_discrete_are(Ad, Bd, Q * period, R * period)
    return np.linalg.solve(R * period + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def vertical_rate_row(trim: Trim) -> np.ndarray:
    """d(zdot)/d(dx) (14,): the linearised depth rate (R v)_3 (M3) about the trim, by central differences."""
    steps = np.diag(_STEP_X)
    x = states_of(trim, np.concatenate((steps, -steps)))
    zdot = np.einsum("nj,nj->n", quat_to_rot(x[:, QUAT])[:, 2], x[:, VEL])
    return (zdot[:N_DEV] - zdot[N_DEV:]) / (2.0 * _STEP_X)


def integral_model(params: GliderParams, trim: Trim) -> tuple[np.ndarray, np.ndarray]:
    """(A (15,15), B (15,3)) of the REGULATED deviations about ``trim`` and two integral states: of the
    pitch error (rad s) and of the depth-rate error (the depth error, m)."""
    A, B = linearise(params, trim)
    n = len(REGULATED)
    C = np.array([np.eye(N_DEV)[DEVIATION_NAMES.index("theta")], vertical_rate_row(trim)])[:, REGULATED]
    Aa = np.block([[A[np.ix_(REGULATED, REGULATED)], np.zeros((n, 2))], [C, np.zeros((2, 2))]])
    return Aa, np.vstack((B[REGULATED], np.zeros((2, 3))))


def regulator(params: GliderParams, trim: Trim, state_max, integral_max, setpoint_max,
              period: float) -> np.ndarray:
    """LQR gain (3, 15) of ``integral_model`` for a control period (s), Bryson weights from the largest
    acceptable values ``state_max`` (13, units of DEVIATION_NAMES), ``integral_max`` (2: rad s, m)
    and ``setpoint_max`` (3)."""
    return discrete_lqr(*integral_model(params, trim), bryson(list(state_max) + list(integral_max)),
                        bryson(setpoint_max), period)
