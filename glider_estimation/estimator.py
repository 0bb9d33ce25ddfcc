"""The flow-gradient estimator: an unscented filter on the full glider model (MODEL.md M1-M13).

Inputs are the vehicle's own sensors only (``glider_sim.simulation.Measurement``):
AHRS attitude, gyro rates, pressure depth, the measured actuator states and,
at the surface, GPS fixes. No position, velocity or truth.

Augmented state (tangent coordinates of the UKF, NED/FRD, SI):

    attitude error (3, body rotation vector; the state holds the quaternion q)
    omega (3)        angular rate, rad/s
    v_r (3)          flow-relative velocity, body axes, m/s
    zeta (1)         depth, m
    V_c (3)          flow at the vehicle, NED m/s   (only for flow models with local_flow)
    theta (k)        flow parameters (flow_models), random walk
    nuisance         pitch_bias (rad), mu_offset (rad), net_mass_error (kg): constants that
                     mimic a shear signal (each optional)

Process model: ``glider_sim.model`` (the equations the simulator integrates),
RK4 over the interval between measurements, in a frame moving with the water
at the vehicle at the start of each step (flow ``V = V_c + G (X - X_0)`` over
the step, so the relative dynamics see the gradient exactly; see
flow_models for why the horizontal current itself drops out). The moving
mass and ballast are known inputs: the measured actuator read-outs (positions
and rates) joined by cubic Hermite pieces, evaluated at every RK4 stage;
``mu_true = mu_measured - mu_offset`` and ``m_b_true = m_b_measured +
net_mass_error``.

Measurement model: ``[roll, pitch + pitch_bias, yaw]`` (ZYX Euler angles,
wrap-aware residuals, the AHRS noise is on these angles), ``omega``, ``zeta``;
noise from the vehicle file's sensor parameters.

Depth-averaged current (``DepthAveragedCurrent``): the GPS fix before a dive
and the first fix after it, minus the dead-reckoned flow-relative track in
between, divided by the time, is the current averaged over the cycle; with
the estimated shear it gives the current at any depth.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.stats import chi2

from glider_sim import model
from glider_sim.flow import FlowSample
from glider_sim.frames import quat_multiply, quat_to_euler, quat_to_rot
from glider_sim.params import ConfigError, GliderParams, as_float, read_yaml, ros_parameters
from glider_sim.simulation import Measurement

from .flow_models import FlowModel, make_flow_model
from .ukf import FilterDivergence, UnscentedKalmanFilter

NUISANCE = ("pitch_bias", "mu_offset", "net_mass_error")   # rad, rad, kg
N_MEAS = 7                                                 # roll, pitch, yaw, omega (3), depth


# ---------------------------------------------------------------- configuration


@dataclass(frozen=True)
class EstimatorConfig:
    """Estimator settings (YAML ``config/estimator.yaml``, ROS parameters of the node). SI, rad."""

    flow_model: str = "depth_shear"          # flow_models.FLOW_MODELS
    linear_entries: tuple = (2, 5)           # row-major indices of G for flow_model 'linear'
    flow_initial_std: float = 0.01           # 1/s
    flow_random_walk: float = 2e-6           # 1/s per sqrt(s)
    local_flow_initial_std: float = 0.3      # m/s (flow models with local_flow)
    local_flow_random_walk: float = 1e-3     # m/s per sqrt(s)
    estimate_pitch_bias: bool = True
    estimate_mu_offset: bool = True
    estimate_net_mass_error: bool = True
    pitch_bias_initial_std: float = math.radians(1.0)      # rad
    mu_offset_initial_std: float = math.radians(2.0)       # rad
    net_mass_error_initial_std: float = 0.01               # kg
    attitude_initial_std: float = math.radians(1.0)        # rad, per axis
    omega_initial_std: float = math.radians(0.5)           # rad/s
    v_r_initial_std: float = 0.1                            # m/s
    depth_initial_std: float = 0.1                          # m
    initial_speed: float = 0.3                              # m/s, forward flow-relative speed at start
    attitude_process_noise: float = 1e-6                    # rad per sqrt(s)
    omega_process_noise: float = 2e-6                       # rad/s per sqrt(s)
    v_r_process_noise: float = 2e-6                         # m/s per sqrt(s)
    depth_process_noise: float = 1e-3                       # m per sqrt(s)
    ukf_alpha: float = 0.6
    ukf_beta: float = 2.0
    ukf_kappa: float = 0.0
    measurements_per_update: int = 1         # odd N: one filter step per N measurements (see FlowEstimator)
    max_step: float = 0.1                    # s, longest RK4 step of the prediction
    max_gap: float = 5.0                     # s, a longer gap between measurements restarts the vehicle states
    min_depth: float = 1.0                   # m, the filter pauses shallower than this (surface)
    gps_gap: float = 30.0                    # s, fixes further apart than this close a dive cycle
    current_prior_std: float = 1.0           # m/s, std of the current before a cycle closed
    nis_window: int = 100                    # filter steps in the NIS average

    def __post_init__(self):
        for f in dataclasses.fields(self):
            name, value = f"estimator.{f.name}", getattr(self, f.name)
            if isinstance(f.default, bool):
                if not isinstance(value, (bool, np.bool_)):
                    raise ConfigError(name, f"must be true or false, got {value!r}")
                value = bool(value)
            elif isinstance(f.default, float):
                value = as_float(name, value)
                if value < 0 or (value == 0 and f.name in _STRICTLY_POSITIVE):
                    raise ConfigError(name, f"must be {'> 0' if f.name in _STRICTLY_POSITIVE else '>= 0'}, "
                                      f"got {value}")
            object.__setattr__(self, f.name, value)
        for name in ("nis_window", "measurements_per_update"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise ConfigError(f"estimator.{name}", f"must be an integer >= 1, got {value!r}")
        if self.measurements_per_update % 2 == 0:
            raise ConfigError("estimator.measurements_per_update",
                              f"must be odd (1, 3, 5, ...), got {self.measurements_per_update}")
        if not 0 < self.ukf_alpha <= 1:
            raise ConfigError("estimator.ukf_alpha", f"must be in (0, 1], got {self.ukf_alpha}")
        entries = np.atleast_1d(np.array(self.linear_entries, dtype=object))
        integral = all(isinstance(e, (int, float, np.integer, np.floating)) and not isinstance(e, bool)
                       and float(e).is_integer() and 0 <= e <= 8 for e in entries)
        if entries.ndim != 1 or not len(entries) or not integral or len(set(entries.tolist())) != len(entries):
            raise ConfigError("estimator.linear_entries", "must be a non-empty list of distinct integers 0..8 "
                              f"(row-major indices 3 i + j of G), got {self.linear_entries!r}")
        object.__setattr__(self, "linear_entries", tuple(int(e) for e in entries))
        make_flow_model(self.flow_model, self.linear_entries)      # validates flow_model

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> "EstimatorConfig":
        """From a mapping of field names (a scenario's ``estimator:`` block); unknown keys refused."""
        known = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in known:
                raise ConfigError(f"estimator.{key}", f"unknown parameter (known: {', '.join(sorted(known))})")
        return cls(**values)

    @classmethod
    def from_file(cls, path: str | Path, overrides: Mapping[str, Any] | None = None) -> "EstimatorConfig":
        """From a ROS 2 parameter file (``/**/estimator: ros__parameters: {...}``) plus overrides."""
        doc = read_yaml(path, "estimator file")
        return cls.from_dict({**ros_parameters(doc, str(path)), **(overrides or {})})

    @property
    def nuisance(self) -> tuple[str, ...]:
        """Names of the nuisance parameters that are estimated."""
        return tuple(n for n in NUISANCE if getattr(self, f"estimate_{n}"))


_STRICTLY_POSITIVE = {"flow_initial_std", "local_flow_initial_std", "pitch_bias_initial_std",
                      "mu_offset_initial_std", "net_mass_error_initial_std", "attitude_initial_std",
                      "omega_initial_std", "v_r_initial_std", "depth_initial_std", "max_step", "max_gap",
                      "gps_gap", "current_prior_std", "ukf_alpha"}


# ---------------------------------------------------------------- state layout


class Layout:
    """Indices of the filter state. ``t_*`` index the tangent (covariance) vector; the state vector
    holds the quaternion in x[0:4], so every other block sits one place later in x than in the tangent."""

    def __init__(self, flow_model: FlowModel, nuisance: tuple[str, ...]):
        self.flow_model, self.nuisance = flow_model, nuisance
        self.t_att, self.t_omega, self.t_v_r, self.t_depth = slice(0, 3), slice(3, 6), slice(6, 9), 9
        k = 10
        self.t_local = slice(k, k + 3 if flow_model.local_flow else k)
        k = self.t_local.stop
        self.t_theta = slice(k, k + flow_model.n_params)
        k = self.t_theta.stop
        self.t_nuisance = {name: k + i for i, name in enumerate(nuisance)}
        self.n = k + len(nuisance)
        self.q = slice(0, 4)
        self.omega, self.v_r, self.depth = _shift(self.t_omega), _shift(self.t_v_r), self.t_depth + 1
        self.local, self.theta = _shift(self.t_local), _shift(self.t_theta)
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


def rotvec_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation vectors (..., 3) (rad)."""
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    sinc = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-300), 0.5 - angle ** 2 / 48.0)
    return np.concatenate((np.cos(half), sinc * r), axis=-1)


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of unit quaternions (..., 4), the short way round."""
    q = np.where(q[..., :1] < 0.0, -q, q)
    s = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    return np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0 / q[..., :1]) * q[..., 1:]


def wrap(a):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def measurement_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Residual of measurement vectors [roll, pitch, yaw, omega, depth], wrap-aware on the angles."""
    d = a - b
    d[..., :3] = wrap(d[..., :3])
    return d


# ---------------------------------------------------------------- process and measurement models


class ActuatorTrack:
    """The measured actuator read-outs as known inputs: [r_px, mu, m_b] (m, rad, kg) and their rates
    at the sample times, joined by cubic Hermite pieces (positions and rates match every sample).

    ``at(t)`` gives positions, rates and the model input u = [rddot_px, muddot, mdot_b] at time t,
    so the propagation sees the actuators where they were, at every RK4 stage, however long the step.
    """

    def __init__(self, samples: list[Measurement]):
        self.t = np.array([m.t for m in samples])
        self.p = np.array([m.actuators for m in samples])
        self.v = np.array([m.actuator_rates for m in samples])

    def at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, rates and u at time(s) t: each (3,) for a scalar t, (M, 3) for M times."""
        t = np.asarray(t, dtype=float)
        j = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2)
        h = (self.t[j + 1] - self.t[j])[..., None]
        s = (t - self.t[j])[..., None]
        s = s / h
        p0, p1, m0, m1 = self.p[j], self.p[j + 1], h * self.v[j], h * self.v[j + 1]
        position = ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * m0
                    + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * m1)
        rate = ((6 * s**2 - 6 * s) * p0 + (3 * s**2 - 4 * s + 1) * m0
                + (-6 * s**2 + 6 * s) * p1 + (3 * s**2 - 2 * s) * m1) / h
        accel = ((12 * s - 6) * p0 + (6 * s - 4) * m0 + (-12 * s + 6) * p1 + (6 * s - 2) * m1) / h**2
        return position, rate, np.concatenate((accel[..., :2], rate[..., 2:]), axis=-1)


def propagate(X: np.ndarray, track: ActuatorTrack, t0: float, t1: float, n_steps: int, layout: Layout,
              p: GliderParams) -> np.ndarray:
    """Filter states X (N, n+1) advanced from t0 to t1 (s) through glider_sim.model, n_steps RK4 steps,
    the moving mass and ballast following the measured track (the mu offset and net-mass error applied)."""
    N = X.shape[0]
    fm = layout.flow_model
    q = X[:, layout.q]
    V_c = X[:, layout.local] if fm.local_flow else np.zeros((N, 3))
    G = fm.gradient(X[:, layout.theta])
    mu_offset, net_mass_error = layout.nuisance_of(X, "mu_offset"), layout.nuisance_of(X, "net_mass_error")
    s = np.zeros((N, model.N_STATE))
    s[:, 2] = X[:, layout.depth]
    s[:, model.QUAT] = q
    s[:, model.VEL] = X[:, layout.v_r] + np.einsum("nji,nj->ni", quat_to_rot(q), V_c)    # v = v_r + R^T V_f (M4)
    s[:, model.OMEGA] = X[:, layout.omega]
    X0 = s[:, model.POS].copy()
    zeros = np.zeros((N, 3))

    def f(state, inputs):
        """Derivative at one RK4 stage (state: a fresh array; its actuator columns are set here)."""
        position, rate, u = inputs
        state[:, model.R_PX], state[:, model.RDOT_PX] = position[0], rate[0]
        state[:, model.MU], state[:, model.MUDOT] = position[1] - mu_offset, rate[1]
        state[:, model.M_B] = position[2] + net_mass_error
        V = V_c + np.einsum("nij,nj->ni", G, state[:, model.POS] - X0)      # linear flow about X0
        return model.derivative(state, u, FlowSample(V, zeros, G), p)

    h = (t1 - t0) / n_steps
    inputs = track.at(t0 + h * np.arange(0.0, n_steps + 0.25, 0.5))     # at every step's start, middle, end
    for i in range(n_steps):
        start, middle, end = ([a[2 * i + k] for a in inputs] for k in (0, 1, 2))
        k1 = f(s, start)
        k2 = f(s + 0.5 * h * k1, middle)
        k3 = f(s + 0.5 * h * k2, middle)
        k4 = f(s + h * k3, end)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    q1 = s[:, model.QUAT] / np.linalg.norm(s[:, model.QUAT], axis=1, keepdims=True)
    V_f = V_c + np.einsum("nij,nj->ni", G, s[:, model.POS] - X0)
    out = X.copy()
    out[:, layout.q] = q1
    out[:, layout.omega] = s[:, model.OMEGA]
    out[:, layout.v_r] = s[:, model.VEL] - np.einsum("nji,nj->ni", quat_to_rot(q1), V_f)      # M4
    out[:, layout.depth] = s[:, 2]
    if fm.local_flow:
        out[:, layout.local] = V_f
    return out


def measure(X: np.ndarray, layout: Layout) -> np.ndarray:
    """Predicted measurements (N, 7): [roll, pitch + pitch_bias, yaw, omega (3), depth]."""
    euler = quat_to_euler(X[:, layout.q])
    euler[:, 1] += layout.nuisance_of(X, "pitch_bias")
    return np.concatenate((euler, X[:, layout.omega], X[:, layout.depth, None]), axis=1)


# ---------------------------------------------------------------- depth-averaged current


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


# ---------------------------------------------------------------- the estimator


@dataclass(frozen=True)
class Diagnostics:
    """Filter health: counts, innovation consistency (NIS), covariance condition."""

    running: bool                       # False before the first submerged measurement and at the surface
    n_updates: int
    n_dropped_nonfinite: int
    n_dropped_out_of_order: int
    n_resets: int
    last_reset_reason: str
    nis: float                          # last normalised innovation squared (chi-square, N_MEAS dof)
    nis_mean: float                     # mean over the last nis_window updates
    nis_bounds: tuple[float, float]     # 95 % chi-square interval of that mean for a consistent filter
    innovation_rms: np.ndarray          # (7,) RMS of each innovation / its std over the window (about 1)
    cov_min_eig: float
    cov_condition: float
    gps_cycles: int                     # dive cycles closed by GPS (depth-averaged current available)


@dataclass(frozen=True)
class FlowEstimate:
    """The estimator's output at time t (NED/FRD, SI)."""

    t: float
    G: np.ndarray                       # (3,3) flow gradient dV/dX, 1/s; 0 where not estimated
    G_std: np.ndarray                   # (3,3) its standard deviation; -1 where not estimated
    flow_param_names: tuple[str, ...]
    flow_params: np.ndarray             # (k,) the estimated entries of G
    flow_cov: np.ndarray                # (k,k)
    current: np.ndarray                 # (3,) current at the vehicle, m/s
    current_cov: np.ndarray             # (3,3)
    omega_f: np.ndarray                 # (3,) half vorticity of G (fluid rotation rate, M4), rad/s
    omega_f_cov: np.ndarray             # (3,3)
    q: np.ndarray                       # (4,) attitude NED <- FRD
    attitude_cov: np.ndarray            # (3,3) of the attitude error, body rotation vector, rad^2
    omega: np.ndarray                   # (3,) rad/s
    omega_cov: np.ndarray               # (3,3)
    v_r: np.ndarray                     # (3,) flow-relative velocity, body, m/s
    v_r_cov: np.ndarray                 # (3,3)
    depth: float                        # m
    nuisance: dict                      # name -> estimate (rad, rad, kg)
    nuisance_std: dict                  # name -> standard deviation
    diagnostics: Diagnostics


class FlowEstimator:
    """Parameter-adaptive UKF for flow gradients, fed with ``Measurement`` objects."""

    def __init__(self, model_params: GliderParams, config: EstimatorConfig = EstimatorConfig()):
        self.params, self.config = model_params, config
        self.flow_model = make_flow_model(config.flow_model, config.linear_entries)
        self.layout = Layout(self.flow_model, config.nuisance)
        n = self.layout.n
        lam = config.ukf_alpha ** 2 * (n + config.ukf_kappa) - n
        if not (n + lam > 0 and lam / (n + lam) + 1.0 - config.ukf_alpha ** 2 + config.ukf_beta >= 0.0):
            raise ConfigError("estimator.ukf_alpha", "with ukf_beta and ukf_kappa must give n + lambda > 0 and a "
                              "non-negative central covariance weight (kappa = 0: alpha^2 + 1/alpha^2 <= 2 + beta), "
                              f"got alpha {config.ukf_alpha}, beta {config.ukf_beta}, kappa {config.ukf_kappa}, n {n}")
        s = model_params.sensors
        N = config.measurements_per_update         # attitude and depth are averaged over N readings
        self.R = np.diag([s.attitude_noise ** 2 / N] * 3 + [s.gyro_noise ** 2] * 3 + [s.depth_noise ** 2 / N])
        self._Q_rate = self._tangent_vector(config.attitude_process_noise, config.omega_process_noise,
                                            config.v_r_process_noise, config.depth_process_noise,
                                            config.local_flow_random_walk, config.flow_random_walk, 0.0) ** 2
        self.n_dropped_nonfinite = self.n_dropped_out_of_order = self.n_resets = self.n_updates = 0
        self.last_reset_reason = ""
        self.last_nis = math.nan                    # NIS of the latest filter step
        self.ukf: UnscentedKalmanFilter | None = None
        self._t = math.nan                          # time of the estimate, s
        self.running = False                        # False before the start and at the surface
        self._last: Measurement | None = None
        self._nis = np.full(config.nis_window, np.nan)
        self._nu2 = np.full((config.nis_window, N_MEAS), np.nan)
        self.current = DepthAveragedCurrent(s.gps_noise, config.gps_gap, config.current_prior_std)

    def _tangent_vector(self, att, omega, v_r, depth, local, theta, nuisance) -> np.ndarray:
        """A tangent-space vector with one value per block (for P0 and Q)."""
        L = self.layout
        d = np.empty(L.n)
        d[L.t_att], d[L.t_omega], d[L.t_v_r], d[L.t_depth] = att, omega, v_r, depth
        d[L.t_local], d[L.t_theta] = local, theta
        for name, i in L.t_nuisance.items():
            d[i] = nuisance[name] if isinstance(nuisance, dict) else nuisance
        return d

    # ------------------------------------------------------------ input handling

    def update(self, m: Measurement) -> None:
        """Take one measurement set (non-finite or out-of-order ones are dropped and counted).

        Every ``measurements_per_update`` (odd N) accepted measurements make one filter
        step at the time of the middle one: attitude and depth averaged over the N
        (noise variance / N), the gyro rates of the middle one (they are precise and
        change too fast to average), and the prediction through all N actuator readings.
        Shallower than ``min_depth`` (at the surface, where the hull leaves the water:
        M13) the filter pauses: the flow and nuisance parameters are held, the track is
        dead-reckoned with the last flow-relative velocity, and the vehicle states restart
        from the measurements on the next dive. A gap longer than ``max_gap`` restarts the
        vehicle states too; a covariance that is no longer positive definite resets
        everything to the priors. Both are counted, with the reason.
        """
        if not _finite(m):
            self.n_dropped_nonfinite += 1
            return
        previous = self._last
        if previous is not None and not m.t > previous.t:
            self.n_dropped_out_of_order += 1
            return
        self._last = m
        if m.gps is not None:
            self.current.fix(m.t, np.array(m.gps))
        if m.depth < self.config.min_depth:
            if previous is not None:
                self._dead_reckon(m.t - previous.t, m.q, m.depth)
            self.running = False
            return
        if self.ukf is None:
            self._start(m)
        elif not self.running:
            self._restart(m)
        elif m.t - previous.t > self.config.max_gap:
            self._log_reset(f"gap of {m.t - previous.t:.1f} s in the measurements (max_gap "
                            f"{self.config.max_gap} s): vehicle states restarted")
            self._restart(m)
        else:
            self._track.append(m)
            self._window.append(m)
            if len(self._window) == self.config.measurements_per_update:
                try:
                    self._step()
                except FilterDivergence as e:
                    self._log_reset(f"filter diverged at t = {m.t:.1f} s: {e}; reset to the priors")
                    self._start(m)

    def _log_reset(self, reason: str) -> None:
        self.n_resets += 1
        self.last_reset_reason = reason

    def _prior_std(self) -> np.ndarray:
        c = self.config
        return self._tangent_vector(c.attitude_initial_std, c.omega_initial_std, c.v_r_initial_std,
                                    c.depth_initial_std, c.local_flow_initial_std, c.flow_initial_std,
                                    {n: getattr(c, f"{n}_initial_std") for n in NUISANCE})

    def _prior(self) -> tuple[np.ndarray, np.ndarray]:
        """Prior state (level attitude, at rest, forward speed initial_speed, parameters zero) and covariance."""
        x = np.zeros(self.layout.n + 1)
        x[self.layout.q] = [1.0, 0.0, 0.0, 0.0]
        x[self.layout.v_r] = [self.config.initial_speed, 0.0, 0.0]
        return x, np.diag(self._prior_std() ** 2)

    def _start(self, m: Measurement) -> None:
        """Everything from the priors, then the vehicle states from the measurement."""
        c = self.config
        self.ukf = UnscentedKalmanFilter(*self._prior(), c.ukf_alpha, c.ukf_beta, c.ukf_kappa,
                                         self.layout.add, self.layout.diff)
        self._restart(m)

    def _restart(self, m: Measurement) -> None:
        """Vehicle states (attitude, rates, depth) from the measurement, the last v_r kept, their priors;
        the flow and nuisance parameters and their covariance kept."""
        L, x, P = self.layout, self.ukf.x.copy(), self.ukf.P.copy()
        x[L.q] = m.q / np.linalg.norm(m.q)
        x[L.omega] = m.omega
        x[L.depth] = m.depth
        vehicle = slice(0, L.t_depth + 1)
        P[vehicle, :] = 0.0
        P[:, vehicle] = 0.0
        P[vehicle, vehicle] = np.diag(self._prior_std()[vehicle] ** 2)
        self.ukf.x, self.ukf.P = x, P
        self.running = True
        self._track = [m]           # actuator readings from the filter time on
        self._window = []           # measurements for the next filter step
        self._t = m.t

    def _step(self) -> None:
        """One filter step at the middle measurement of the window."""
        L, window, N = self.layout, self._window, self.config.measurements_per_update
        k = len(self._track) - 1 - N // 2         # the window is the end of the track
        mid = self._track[k]
        track = ActuatorTrack(self._track[:k + 1])
        dt = mid.t - self._t
        n_steps = max(1, math.ceil(dt / self.config.max_step - 1e-9))
        self.ukf.predict(lambda X: propagate(X, track, self._t, mid.t, n_steps, L, self.params),
                         np.diag(self._Q_rate * dt))
        euler = quat_to_euler(np.array([m.q for m in window]))
        euler = euler[0] + wrap(euler - euler[0])              # unwrapped about the first
        z = np.concatenate((euler.mean(axis=0), mid.omega, [np.mean([m.depth for m in window])]))
        innovation = self.ukf.update(z, lambda X: measure(X, L), self.R, measurement_diff)
        i = self.n_updates % self.config.nis_window
        self._nis[i] = self.last_nis = innovation.nis
        self._nu2[i] = innovation.nu ** 2 / np.diag(innovation.S)
        self.n_updates += 1
        self._t = mid.t
        self._track = self._track[k:]
        self._window = []
        self._dead_reckon(dt, self.ukf.x[L.q], self.ukf.x[L.depth])

    def _dead_reckon(self, dt: float, q: np.ndarray, depth: float) -> None:
        """Advance the flow-relative track over dt (s) with the estimated (or prior) v_r at attitude q."""
        x, P = (self.ukf.x, self.ukf.P) if self.ukf is not None else self._prior()
        L = self.layout
        R = quat_to_rot(q)
        v_ned_cov = R @ P[L.t_v_r, L.t_v_r] @ R.T
        self.current.advance(dt, (R @ x[L.v_r])[:2], math.sqrt(v_ned_cov[0, 0] + v_ned_cov[1, 1]), depth)

    # ------------------------------------------------------------ output

    def estimate(self) -> FlowEstimate:
        """The current estimate; before the first submerged measurement, the priors (attitude level)."""
        x, P = (self.ukf.x, self.ukf.P) if self.ukf is not None else self._prior()
        L, fm = self.layout, self.flow_model
        theta, theta_cov = x[L.theta], P[L.t_theta, L.t_theta]
        shear, shear_cov = _depth_column(fm, theta, theta_cov)
        current, current_cov = self.current.current_at(x[L.depth], shear, shear_cov)
        A = np.array([_half_vorticity(fm.gradient(e)) for e in np.eye(fm.n_params)]).T    # omega_f = A theta
        eig = np.linalg.eigvalsh(P)
        return FlowEstimate(
            t=self._t, G=fm.gradient(theta), G_std=fm.gradient_std(theta_cov), flow_param_names=fm.param_names,
            flow_params=theta.copy(), flow_cov=theta_cov.copy(), current=current, current_cov=current_cov,
            omega_f=A @ theta, omega_f_cov=A @ theta_cov @ A.T,
            q=x[L.q].copy(), attitude_cov=P[L.t_att, L.t_att].copy(),
            omega=x[L.omega].copy(), omega_cov=P[L.t_omega, L.t_omega].copy(),
            v_r=x[L.v_r].copy(), v_r_cov=P[L.t_v_r, L.t_v_r].copy(), depth=float(x[L.depth]),
            nuisance={n: float(x[i]) for n, i in L.i_nuisance.items()},
            nuisance_std={n: math.sqrt(P[i, i]) for n, i in L.t_nuisance.items()},
            diagnostics=self._diagnostics(eig[0], eig[-1] / eig[0]))

    def _diagnostics(self, min_eig: float, condition: float) -> Diagnostics:
        w = min(self.n_updates, self.config.nis_window)
        return Diagnostics(
            running=self.running, n_updates=self.n_updates,
            n_dropped_nonfinite=self.n_dropped_nonfinite, n_dropped_out_of_order=self.n_dropped_out_of_order,
            n_resets=self.n_resets, last_reset_reason=self.last_reset_reason,
            nis=float(self._nis[(self.n_updates - 1) % self.config.nis_window]) if w else math.nan,
            nis_mean=float(np.nanmean(self._nis)) if w else math.nan,
            nis_bounds=nis_bounds(max(w, 1)),
            innovation_rms=np.sqrt(np.nanmean(self._nu2, axis=0)) if w else np.full(N_MEAS, math.nan),
            cov_min_eig=float(min_eig), cov_condition=float(condition), gps_cycles=self.current.cycles)


@functools.lru_cache(maxsize=None)
def nis_bounds(w: int) -> tuple[float, float]:
    """95 % interval of the mean of w NIS values of a consistent filter (chi-square, N_MEAS w dof, / w)."""
    return chi2.ppf(0.025, N_MEAS * w) / w, chi2.ppf(0.975, N_MEAS * w) / w


def _half_vorticity(G: np.ndarray) -> np.ndarray:
    """omega_f = vee((G - G^T) / 2), the fluid rotation rate (M4), in the axes of G."""
    return 0.5 * np.array([G[2, 1] - G[1, 2], G[0, 2] - G[2, 0], G[1, 0] - G[0, 1]])


def _depth_column(fm: FlowModel, theta: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shear [dU/dz, dV/dz] (entries 2 and 5 of G) and its covariance, zero where not estimated."""
    shear, shear_cov = np.zeros(2), np.zeros((2, 2))
    idx = [(a, fm.entries.index(e)) for a, e in enumerate((2, 5)) if e in fm.entries]
    for a, i in idx:
        shear[a] = theta[i]
        for b, j in idx:
            shear_cov[a, b] = cov[i, j]
    return shear, shear_cov


def _finite(m: Measurement) -> bool:
    """All fields finite and of the right size, the quaternion of (nearly) unit norm, GPS finite when present."""
    try:
        q = np.asarray(m.q, dtype=float)
        parts = [np.ravel(np.asarray(a, dtype=float)) for a in (m.q, m.omega, m.actuators, m.actuator_rates)]
        values = np.concatenate(parts + [np.array([m.t, m.depth], dtype=float)]
                                + ([np.asarray(m.gps, dtype=float)] if m.gps is not None else []))
    except (TypeError, ValueError):
        return False
    sizes_ok = [len(a) for a in parts] == [4, 3, 3, 3] and (m.gps is None or len(m.gps) == 2)
    return sizes_ok and bool(np.all(np.isfinite(values))) and abs(np.sqrt(q @ q) - 1.0) < 1e-3
