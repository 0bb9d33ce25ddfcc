"""The simpler motion models of MODEL.md section 10: kinematic and dynamic particle.

Both fly the glide that the full model's trim gives for the same actuator
set-points (``steady_glide``), in the same flow, from the same initial
position, so that any difference from the full model is the modelling's, not
the command's. Inertial NED, SI, angles in rad; the glide path angle
``gamma`` is positive diving.

- Kinematic particle: the commanded flow-relative velocity plus the local flow,
  no dynamics (P1).
- Dynamic particle: a point mass ``m`` with the added mass of ``M_f`` along the
  flow-relative path, acted on by ``mtilde g``, lift and drag at the trim angle
  of attack, and the Froude-Krylov and added-mass forces of M8 (P2). Its
  attitude has no dynamics: it is slaved to the flow-relative velocity (wings
  level, pitch = trim alpha - path angle, yaw = heading of v_r).

Both are stepped with classical RK4 at the scenario's ``dt`` and report rows
with the full model's CSV columns (see ``run_particle``). P1 and P2 are this
module's labels for the two equations (MODEL.md section 10 does not number them).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from glider_sim.flow import FlowSample
from glider_sim.frames import euler_to_quat, quat_to_euler, quat_to_rot
from glider_sim.model import M_B, MU, N_STATE, OMEGA, QUAT, R_PX, VEL, derivative
from glider_sim.params import ConfigError, GliderParams
from glider_sim.scenario import Scenario, every

PARTICLE_MODELS = ("dynamic_particle", "kinematic_particle")
_STILL_WATER = FlowSample(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3, 3)))
_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Glide:
    """A wings-level steady glide of the full model in still water (SI, rad, gamma positive diving)."""

    V: float        # flow-relative speed, m/s
    gamma: float    # glide path angle below the horizontal, rad
    alpha: float    # angle of attack, rad
    theta: float    # pitch, rad (theta = alpha - gamma)


def _glide_state(z: np.ndarray, setpoint: np.ndarray) -> np.ndarray:
    """Full-model state of a wings-level glide: z = [u, w, theta], heading north, at the origin."""
    x = np.zeros(N_STATE)
    x[QUAT] = euler_to_quat(0.0, z[2], 0.0)
    x[VEL] = [z[0], 0.0, z[1]]
    x[[R_PX, MU, M_B]] = setpoint
    return x


def steady_glide(params: GliderParams, setpoint: np.ndarray) -> Glide:
    """The full model's steady glide (M6 accelerations zero) at fixed set-points [r_px, mu, m_b].

    Wings level only (``mu = 0``): then the glide is in the vertical plane and three
    equations (surge and heave force, pitch moment) fix u, w and theta. The guess is on
    the small-alpha branch (MODEL.md section 7), mirrored for a climb (m_b < m_b0).
    """
    setpoint = np.asarray(setpoint, dtype=float)
    if setpoint[1] != 0.0:
        raise ConfigError("actuators.mu", f"the particle models fly wings-level glides only (mu = 0), "
                          f"got {setpoint[1]:g} rad")
    net = setpoint[2] - params.vehicle.m_b0
    if net == 0.0:
        raise ConfigError("actuators.m_b", f"a glide needs m_b != m_b0 = {params.vehicle.m_b0:g} kg "
                          "(neutral buoyancy does not glide)")
    s = np.sign(net)                       # +1 dive, -1 climb
    no_input = np.zeros(3)

    def accelerations(z):
        xdot = derivative(_glide_state(z, setpoint), no_input, _STILL_WATER, params)
        return np.array([xdot[VEL][0], xdot[VEL][2], xdot[OMEGA][1]])     # udot, wdot, qdot

    sol = root(accelerations, [0.35, s * 0.02, -s * 0.35], tol=1e-13)
    u, w, theta = sol.x
    alpha = float(np.arctan2(w, u))
    # judged by the residual, not sol.success (which also reports "no further improvement" at round-off)
    if u <= 0 or np.max(np.abs(accelerations(sol.x))) > 1e-9 or abs(alpha) > np.radians(15):
        raise ConfigError("initial.actuators", f"no steady small-alpha glide found for set-point "
                          f"{setpoint.tolist()} ({sol.message})")
    return Glide(V=float(np.hypot(u, w)), gamma=float(alpha - theta), alpha=alpha, theta=float(theta))


def kinematic_velocity(fs: FlowSample, glide: Glide, psi: float) -> np.ndarray:
    """Xdot (N, 3) of the kinematic particle (P1), NED m/s.

    MODEL.md section 10 writes the vertical component as ``-sin gamma``; with gamma
    positive diving and zeta positive down (NED) a dive must have zeta increasing, so
    the correct component is ``+sin gamma``, used here.
    """
    cg = np.cos(glide.gamma)
    direction = np.array([cg * np.cos(psi), cg * np.sin(psi), np.sin(glide.gamma)])
    return fs.V + glide.V * direction                                          # P1


def _wind_axes(v_r: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """|v_r| and two of the wings-level flow axes (NED): w1 along v_r and w3 = w1 x w2, where
    w2 = [-sin psi, cos psi, 0] is horizontal to starboard (psi the heading of v_r)."""
    V = float(np.linalg.norm(v_r))
    w1 = v_r / max(V, 1e-12)
    psi = np.arctan2(v_r[1], v_r[0])
    c, s = np.cos(psi), np.sin(psi)
    return V, w1, np.array([-w1[2] * c, -w1[2] * s, w1[0] * c + w1[1] * s])


def path_added_mass(params: GliderParams, alpha: float) -> float:
    """Added mass of M_f along the flow-relative path at angle of attack alpha (kg)."""
    w1_b = np.array([np.cos(alpha), 0.0, np.sin(alpha)])
    return float(w1_b @ params.vehicle.M_f @ w1_b)


def dynamic_acceleration(X: np.ndarray, Xdot: np.ndarray, fs: FlowSample, glide: Glide, m: float,
                         params: GliderParams) -> np.ndarray:
    """Xddot (3,) of the dynamic particle (P2), NED m/s^2, at position X, velocity Xdot.

    M8 for a point (c = 0, C_f = 0) that does not rotate, with M_f replaced by the
    scalar added mass m_a along the path:
      (m + m_a) Xddot = mtilde g e3 + mbar (dV/dt + G V) + m_a (dV/dt + G Xdot)
                        - m_a G^T v_r + F_visc                                  (P2)
    F_visc is M11/M12 at alpha = trim alpha, beta = 0, in the flow axes of v_r.
    """
    vp = params.vehicle
    V_f, dVdt, G = fs.V[0], fs.dVdt[0], fs.G[0]
    v_r = Xdot - V_f
    V, w1, w3 = _wind_axes(v_r)
    m_a = path_added_mass(params, glide.alpha)
    D = (vp.K_D0 + vp.K_D * glide.alpha**2) * V**2                              # M12
    L = (vp.K_L0 + vp.K_L * glide.alpha) * V**2
    F_visc = -D * w1 - L * w3 - vp.d_v * v_r
    f = ((m - vp.mbar) * vp.g * _E3
         + vp.mbar * (dVdt + G @ V_f)                    # Froude-Krylov
         + m_a * (dVdt + G @ Xdot) - m_a * G.T @ v_r     # added mass: M_f vdot_f - G^T P
         + F_visc)
    return f / (m + m_a)


def _rk4(f, t: float, y: np.ndarray, dt: float) -> np.ndarray:
    k1 = f(t, y)
    k2 = f(t + 0.5 * dt, y + 0.5 * dt * k1)
    k3 = f(t + 0.5 * dt, y + 0.5 * dt * k2)
    k4 = f(t + dt, y + dt * k3)
    return y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _row(t: float, X: np.ndarray, Xdot: np.ndarray, v_r: np.ndarray, glide: Glide,
         setpoint: np.ndarray) -> np.ndarray:
    """One CSV_COLUMNS row with the attitude slaved to v_r (roll 0, pitch alpha - path angle)."""
    V, w1, _ = _wind_axes(v_r)
    psi = np.arctan2(v_r[1], v_r[0])
    theta = glide.alpha - np.arcsin(np.clip(w1[2], -1.0, 1.0))      # theta = alpha - gamma
    q = euler_to_quat(0.0, theta, psi)
    v_body = quat_to_rot(q).T @ Xdot
    return np.concatenate(([t], X, q, v_body, np.zeros(3), setpoint[:2], [0.0, 0.0], setpoint[2:],
                           [0.0, theta, psi], [V, glide.alpha, 0.0, 0.0]))


def run_particle(scn: Scenario, model: str) -> tuple[np.ndarray, np.ndarray]:
    """Fly a particle model through the scenario; rows every 1/output_rate s, t = 0 included.

    ``model`` is ``dynamic_particle`` or ``kinematic_particle``. The glide at each time
    is ``steady_glide`` of the scheduled (or held) set-point, switched instantly; the
    kinematic particle keeps the initial yaw as its heading, the dynamic one starts
    with the full model's initial inertial velocity. Returns times (M,) and a table
    (M, 26) with the columns of ``CSV_COLUMNS``. Columns a particle does not have are
    filled so: attitude slaved to v_r (see the module doc); p, q, r = 0 (no attitude
    dynamics); r_px, mu, m_b = the set-point, rdot_px = mudot = 0 (no actuators);
    beta = 0; alpha = the trim alpha; energy = 0 (not modelled).
    """
    if model not in PARTICLE_MODELS:
        raise ConfigError("model", f"must be one of {', '.join(PARTICLE_MODELS)}, got {model!r}")
    if scn.actuator_mode == "controller":
        raise ConfigError("actuators.mode", "the particle models fly set-points: use hold or schedule, "
                          "not controller")
    params, flow = scn.params, scn.flow
    glides: dict[tuple, Glide] = {}

    def glide_at(t: float) -> tuple[Glide, np.ndarray]:
        sp = scn.setpoint_at(t)
        key = tuple(sp)
        if key not in glides:
            glides[key] = steady_glide(params, sp)
        return glides[key], sp

    psi = quat_to_euler(scn.x0[QUAT])[2]
    vp = params.vehicle
    if model == "kinematic_particle":
        y = scn.x0[:3].copy()                     # state: X

        def rate(t, y, glide, sp):
            return kinematic_velocity(flow.sample(y[None, :], t), glide, psi)[0]        # P1

        def position_velocity(t, y, glide, sp):
            return y, rate(t, y, glide, sp)
    else:
        y = np.concatenate((scn.x0[:3], quat_to_rot(scn.x0[QUAT]) @ scn.x0[VEL]))   # state: X, Xdot

        def rate(t, y, glide, sp):
            m = vp.m_rb + vp.m_p + sp[2]
            fs = flow.sample(y[None, :3], t)
            return np.concatenate((y[3:], dynamic_acceleration(y[:3], y[3:], fs, glide, m, params)))  # P2

        def position_velocity(t, y, glide, sp):
            return y[:3], y[3:]

    n = int(round(scn.duration / scn.dt))
    out_k = every(scn.output_rate, scn.dt, "output_rate")
    times, rows = [], []
    for i in range(n + 1):
        t = i * scn.dt
        glide, sp = glide_at(t)
        if i % out_k == 0:
            X, Xdot = position_velocity(t, y, glide, sp)
            times.append(t)
            rows.append(_row(t, X, Xdot, Xdot - flow.velocity(X[None, :], t)[0], glide, sp))
        if i < n:
            y = _rk4(lambda tt, yy: rate(tt, yy, glide, sp), t, y, scn.dt)
    return np.array(times), np.array(rows)
