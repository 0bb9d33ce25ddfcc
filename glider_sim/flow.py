"""Flow fields V_f(X, t) of MODEL.md section 4: velocity, partial time derivative, gradient.

Every flow is sampled at N points at once: ``X`` is (N, 3) NED position in m,
``t`` a time in s (a float, or an (N,) array with one time per point). The
result is a ``FlowSample`` in the inertial NED frame, SI units, with the
gradient ``G_ij = dV_i / dX_j``. Body-frame quantities (v_f, G_b, omega_f) are
the model's business, not this module's.

Flows are built from a mapping ``{type: ..., **params}`` by ``make_flow``:

    uniform     {V}                                 V = V
    tidal       {V_mean, V_amp, period, phase}      V = V_mean + V_amp sin(2 pi t / period + phase)
    linear      {V0, G}                             V = V0 + G X
    stagnation  {a}                                 V = [a xi, -a eta, 0]
    vortex      {center, circulation, core_radius}  Lamb-Oseen vortex, vertical axis
    sum         {flows: [spec, ...]}                sum of the listed flows
    grid        {file}                              trilinear in space, linear in time, from an .npz

Keys are refused if unknown; a bad value raises ``ConfigError`` naming it
(``flow.V0``, ``flow.flows[1].period``, ...).
"""
from __future__ import annotations

import math
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from glider_sim.jit import njit
from glider_sim.errors import ConfigError
from glider_sim.checks import as_float, as_matrix3, as_real_array, as_vector, check_positive, check_range, read_yaml


MAX_SPEED = 10.0                # m/s, any component of a flow velocity (ocean currents reach ~3 m/s)
MAX_GRADIENT = 1.0              # 1/s, any entry of a flow gradient (and the stagnation rate a)
MIN_CORE_RADIUS = 1.0           # m: a vortex narrower than a glider is outside a model that samples the flow at its CB
MIN_PERIOD, MAX_PERIOD = 1.0, 1e9   # s, of a tidal flow
MAX_EXTENT = 2e7                # m: coordinates, grid axes and vortex sizes (half the Earth's circumference)
MAX_GRID_BYTES = 2 ** 30        # an .npz grid, on disk and uncompressed
MAX_GRID_POINTS = 10 ** 7       # nodes of a grid (all axes together)


@dataclass(frozen=True)
class FlowSample:
    """The flow at N points, inertial NED, SI."""

    V: np.ndarray      # (N, 3) flow velocity V_f, m/s
    dVdt: np.ndarray   # (N, 3) partial time derivative dV_f/dt, m/s^2
    G: np.ndarray      # (N, 3, 3) gradient G_ij = dV_i/dX_j, 1/s


class Flow:
    """Base class: a flow field V_f(X, t) in NED."""

    def sample(self, X: np.ndarray, t) -> FlowSample:
        """Velocity, partial time derivative and gradient at points X (N, 3), NED m, time t s."""
        raise NotImplementedError

    def velocity(self, X: np.ndarray, t) -> np.ndarray:
        """Flow velocity (N, 3), m/s, NED."""
        return self.sample(X, t).V

    def affine(self, t: float):
        """``(V0, dV0dt, G)`` when the flow is ``V = V0(t) + G X`` everywhere at time t (the plant then
        integrates a step in one compiled call), else None."""
        return None


def _filled(n: int, value: np.ndarray) -> np.ndarray:
    """A new (n, *value.shape) array, each row a copy of ``value``."""
    out = np.empty((n,) + value.shape)
    out[:] = value
    return out


class UniformFlow(Flow):
    """Steady uniform current V (NED, m/s)."""

    def __init__(self, V, name: str = "flow"):
        self.V = _velocity(f"{name}.V", V)

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        return FlowSample(_filled(n, self.V), np.zeros((n, 3)), np.zeros((n, 3, 3)))

    def affine(self, t: float):
        return self.V, np.zeros(3), np.zeros((3, 3))


class TidalFlow(Flow):
    """Uniform current oscillating in time: V = V_mean + V_amp sin(2 pi t / period + phase),
    dV/dt = V_amp (2 pi / period) cos(2 pi t / period + phase).

    ``period`` in s (> 0), ``phase`` in rad; vectors NED, m/s.
    """

    def __init__(self, V_amp, period, V_mean=(0.0, 0.0, 0.0), phase=0.0, name: str = "flow"):
        self.V_mean = _velocity(f"{name}.V_mean", V_mean)
        self.V_amp = _velocity(f"{name}.V_amp", V_amp)
        self.period = as_float(f"{name}.period", period)
        check_positive(f"{name}.period", self.period)
        check_range(f"{name}.period", self.period, MIN_PERIOD, MAX_PERIOD, "s")
        self.phase = as_float(f"{name}.phase", phase)
        self._omega = 2.0 * math.pi / self.period
        self._dV_amp = self._omega * self.V_amp       # amplitude of dV/dt, m/s^2

    def affine(self, t: float):
        arg = self._omega * float(t) + self.phase
        return self.V_mean + self.V_amp * math.sin(arg), self._dV_amp * math.cos(arg), np.zeros((3, 3))

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        if np.ndim(t) == 0:                           # one time for all points
            V, dVdt, _ = self.affine(t)
            V, dVdt = _filled(n, V), _filled(n, dVdt)
        else:                                         # one time per point, (N,)
            arg = (self._omega * np.asarray(t, dtype=float) + self.phase)[:, None]
            V = self.V_mean + self.V_amp * np.sin(arg)
            dVdt = self._dV_amp * np.cos(arg)
        return FlowSample(V, dVdt, np.zeros((n, 3, 3)))


class LinearFlow(Flow):
    """Steady flow with a constant gradient: V = V0 + G X (NED; V0 m/s, G 1/s).

    Covers vertical shear (e.g. G[0][2] = dV_xi/dzeta). ``G`` as a nested 3x3 or a
    flat row-major 9-list. Not necessarily incompressible: trace(G) is its divergence.
    """

    def __init__(self, G, V0=(0.0, 0.0, 0.0), name: str = "flow"):
        self.V0 = _velocity(f"{name}.V0", V0)
        self.G = as_matrix3(f"{name}.G", G)
        check_range(f"{name}.G", self.G, -MAX_GRADIENT, MAX_GRADIENT, "1/s")
        self._GT = self.G.T.copy()

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        return FlowSample(X @ self._GT + self.V0, np.zeros((n, 3)), _filled(n, self.G))

    def affine(self, t: float):
        return self.V0, np.zeros(3), self.G


class StagnationFlow(Flow):
    """2-D stagnation-point flow in the horizontal plane: V = [a xi, -a eta, 0], a in 1/s."""

    def __init__(self, a, name: str = "flow"):
        self.a = as_float(f"{name}.a", a)
        check_range(f"{name}.a", self.a, -MAX_GRADIENT, MAX_GRADIENT, "1/s")
        self._G = np.diag([self.a, -self.a, 0.0])

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        V = np.zeros((n, 3))
        V[:, 0] = self.a * X[:, 0]
        V[:, 1] = -self.a * X[:, 1]
        return FlowSample(V, np.zeros((n, 3)), _filled(n, self._G))

    def affine(self, t: float):
        return np.zeros(3), np.zeros(3), self._G


class VortexFlow(Flow):
    """Lamb-Oseen vortex with a vertical axis through ``center`` = [xi_c, eta_c] (m).

    Azimuthal speed u_theta(r) = circulation / (2 pi r) (1 - exp(-r^2 / core_radius^2)):
    smooth everywhere, solid-body rotation near the axis, a potential vortex far out.
    Sense: ``circulation`` > 0 (m^2/s) turns COUNTER-CLOCKWISE SEEN FROM ABOVE (north
    towards west, like a northern-hemisphere cyclone). In NED, with zeta down, that is a
    negative rotation about i3: the vertical vorticity dV_eta/dxi - dV_xi/deta is
    -circulation / (pi core_radius^2) on the axis. No vertical velocity, no depth dependence.
    """

    def __init__(self, circulation, core_radius, center=(0.0, 0.0), name: str = "flow"):
        self.center = as_vector(f"{name}.center", center, 2)
        self.circulation = as_float(f"{name}.circulation", circulation)
        self.core_radius = as_float(f"{name}.core_radius", core_radius)
        check_positive(f"{name}.core_radius", self.core_radius)
        check_range(f"{name}.core_radius", self.core_radius, MIN_CORE_RADIUS, MAX_EXTENT, "m (wider than the glider, "
                    "narrower than the Earth)")
        check_range(f"{name}.center", self.center, -MAX_EXTENT, MAX_EXTENT, "m")
        peak = 0.638 * abs(self.circulation) / (2.0 * math.pi * self.core_radius)   # at r = 1.12 core_radius
        if peak > MAX_SPEED:
            raise ConfigError(f"{name}.circulation", f"gives a peak speed of {peak:.3g} m/s at core_radius "
                              f"{self.core_radius:g} m, more than the {MAX_SPEED:g} m/s allowed: |circulation| "
                              f"must be <= {MAX_SPEED * 2.0 * math.pi * self.core_radius / 0.638:.4g} m^2/s")
        self._k = self.circulation / (2.0 * math.pi * self.core_radius**2)

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        V, G = np.zeros((n, 3)), np.zeros((n, 3, 3))
        _lamb_oseen(np.ascontiguousarray(X, dtype=float), self.center[0], self.center[1], self._k,
                    self.core_radius, V, G)
        return FlowSample(V, np.zeros((n, 3)), G)


@njit
def _lamb_oseen(X, xi_c, eta_c, k, core_radius, V, G):
    """Velocity V (N,3) and gradient G (N,3,3) of the Lamb-Oseen vortex at X (N,3); k = Gamma/(2 pi rc^2)."""
    for n in range(X.shape[0]):
        dxi, deta = X[n, 0] - xi_c, X[n, 1] - eta_c
        x = (dxi * dxi + deta * deta) / core_radius**2
        # u_theta / r = k g(x), g(x) = (1 - exp(-x)) / x, x = r^2 / core_radius^2.
        # Closed forms for x >= 1e-3; near the axis a Taylor series (no 0/0, no cancellation).
        if x >= 1e-3:
            one_minus_e = -math.expm1(-x)
            g = one_minus_e / x
            dg = (x - (1.0 + x) * one_minus_e) / (x * x)     # g'(x) = (x e^-x - (1 - e^-x)) / x^2
        else:
            g = 1.0 - x / 2.0 + x**2 / 6.0 - x**3 / 24.0
            dg = -0.5 + x / 3.0 - x**2 / 8.0 + x**3 / 30.0
        f = k * g                                   # u_theta / r, 1/s
        h = 2.0 * k * dg / core_radius**2            # 2 d(u_theta / r) / d(r^2), 1/(m^2 s)
        V[n, 0] = f * deta                          # counter-clockwise seen from above
        V[n, 1] = -f * dxi
        G[n, 0, 0] = h * dxi * deta
        G[n, 0, 1] = f + h * deta * deta
        G[n, 1, 0] = -f - h * dxi * dxi
        G[n, 1, 1] = -h * dxi * deta


class SumFlow(Flow):
    """The sum of several flows (velocities, time derivatives and gradients add)."""

    def __init__(self, flows: Sequence[Flow], name: str = "flow"):
        if len(flows) == 0:
            raise ConfigError(f"{name}.flows", "must be a non-empty list of flows")
        self.flows = tuple(flows)

    def sample(self, X, t) -> FlowSample:
        samples = [f.sample(X, t) for f in self.flows]
        return FlowSample(sum(s.V for s in samples), sum(s.dVdt for s in samples),
                          sum(s.G for s in samples))

    def affine(self, t: float):
        parts = [f.affine(t) for f in self.flows]
        if any(p is None for p in parts):
            return None
        return tuple(sum(p[i] for p in parts) for i in range(3))


def _velocity(name: str, value: Any) -> np.ndarray:
    """A flow velocity (NED, m/s): 3 finite numbers, each within +-MAX_SPEED."""
    V = as_vector(name, value)
    check_range(name, V, -MAX_SPEED, MAX_SPEED, "m/s")
    return V


def _axis(name: str, key: str, a: Any) -> np.ndarray:
    """A 1-D strictly increasing finite axis of at least 2 points."""
    a = np.ascontiguousarray(as_real_array(name, a, f"array '{key}'", finite=False))
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or not np.all(np.diff(a) > 0):
        raise ConfigError(name, f"array '{key}' must be 1-D, finite, strictly increasing, "
                          f"with at least 2 points (got shape {a.shape})")
    check_range(name, a, -MAX_EXTENT, MAX_EXTENT, f"(array '{key}', m or s)")
    return a


class GridFlow(Flow):
    """Gridded flow: trilinear in space, linear in time.

    Axes ``xi, eta, zeta`` (m, NED) and optionally ``t`` (s) are 1-D strictly
    increasing (not necessarily evenly spaced); ``V`` is (nt, nxi, neta, nzeta, 3)
    with ``t``, or (nxi, neta, nzeta, 3) for a steady field, m/s NED. The gradient is
    the exact derivative of the trilinear interpolant in each cell (so it jumps across
    cell faces), and dVdt the exact derivative of the linear-in-time interpolant.
    Outside the grid (in space or time) each coordinate is clamped to the boundary:
    the velocity is the boundary value and the derivative along a clamped coordinate
    is zero (the exact derivative of the clamped interpolant).
    """

    def __init__(self, xi, eta, zeta, V, t=None, name: str = "flow"):
        self.xi, self.eta, self.zeta = (_axis(name, k, a) for k, a in (("xi", xi), ("eta", eta), ("zeta", zeta)))
        nxi, neta, nzeta = len(self.xi), len(self.eta), len(self.zeta)
        V = as_real_array(name, V, "array 'V'")
        if t is None:
            if V.shape != (nxi, neta, nzeta, 3):
                raise ConfigError(name, f"array 'V' must have shape (nxi, neta, nzeta, 3) = "
                                  f"{(nxi, neta, nzeta, 3)} when there is no 't', got {V.shape}")
            self.t = np.array([0.0, 1.0])   # a steady field: both time corners read the one slice
            t_stride = 0
        else:
            self.t = _axis(name, "t", t)
            if V.shape != (len(self.t), nxi, neta, nzeta, 3):
                raise ConfigError(name, f"array 'V' must have shape (nt, nxi, neta, nzeta, 3) = "
                                  f"{(len(self.t), nxi, neta, nzeta, 3)}, got {V.shape}")
            t_stride = nxi * neta * nzeta
        if not np.all(np.isfinite(V)):
            raise ConfigError(name, "array 'V' contains non-finite values")
        check_range(name, V, -MAX_SPEED, MAX_SPEED, "m/s (array 'V')")
        self.V = V
        self._axes = (self.t, self.xi, self.eta, self.zeta)
        self._V_flat = V.reshape(-1, 3)
        self._stride = np.array([t_stride, neta * nzeta, nzeta, 1])   # in rows of _V_flat

    @classmethod
    def from_file(cls, path: str | Path, name: str = "flow") -> "GridFlow":
        """Read an ``.npz`` with arrays xi, eta, zeta, V and optional t."""
        allowed = ("xi", "eta", "zeta", "t", "V")
        size = Path(path).stat().st_size
        if size > MAX_GRID_BYTES:
            raise ConfigError(name, f"grid file {str(path)!r}: {size} bytes, more than the {MAX_GRID_BYTES} allowed")
        try:
            data = np.load(path, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive of named arrays")
            with data:
                unpacked = sum(info.file_size for info in data.zip.infolist())
                if unpacked > MAX_GRID_BYTES:
                    raise ValueError(f"{unpacked} bytes uncompressed, more than the {MAX_GRID_BYTES} allowed")
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
            reason = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise ConfigError(name, f"cannot read grid file {str(path)!r}: {reason}") from None
        for k in arrays:
            if k not in allowed:
                raise ConfigError(name, f"{path}: unknown array {k!r} (allowed: {', '.join(allowed)})")
        for k in ("xi", "eta", "zeta", "V"):
            if k not in arrays:
                raise ConfigError(name, f"{path}: array {k!r} missing (needs xi, eta, zeta, V; t optional)")
        points = int(np.prod([arrays[k].size for k in ("xi", "eta", "zeta", "t") if k in arrays]))
        if points > MAX_GRID_POINTS:
            raise ConfigError(name, f"{path}: {points} grid nodes, more than the {MAX_GRID_POINTS} allowed")
        return cls(**arrays, name=name)

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        Q = np.empty((n, 4))                     # coordinates (t, xi, eta, zeta) per point
        Q[:, 0] = t
        Q[:, 1:] = X
        R = np.empty((n, 5, 3))                  # V, dV/dt, dV/dxi, dV/deta, dV/dzeta
        _quadrilinear(Q, self._axes, self._V_flat, self._stride, R)
        return FlowSample(R[:, 0], R[:, 1], R[:, 2:].transpose(0, 2, 1))  # G_ij = dV_i/dX_j


@njit
def _quadrilinear(Q, axes, V_flat, stride, R):
    """The interpolant (linear along each of the 4 axes t, xi, eta, zeta) at points Q (N,4) and its
    derivatives along the axes: R[n] = [V, dV/dt, dV/dxi, dV/deta, dV/dzeta] (5,3)."""
    s, d = np.empty(4), np.empty(4)
    for n in range(Q.shape[0]):
        base = 0
        for k in range(4):
            a = axes[k]
            i = min(max(np.searchsorted(a, Q[n, k], side="right") - 1, 0), len(a) - 2)   # the cell
            q = min(max(Q[n, k], a[0]), a[-1])                         # clamped to the grid
            inv_h = 1.0 / (a[i + 1] - a[i])
            s[k] = (q - a[i]) * inv_h                                  # position within the cell, 0..1
            d[k] = inv_h if q == Q[n, k] else 0.0                      # d s / d coordinate, 0 where clamped
            base += i * stride[k]
        R[n] = 0.0
        for corner in range(16):                 # node o_k = 0 or 1 along each axis k
            row = base
            for k in range(4):
                row += ((corner >> k) & 1) * stride[k]
            for out in range(5):                 # weight: prod_k (1 - s_k or s_k), with (-d_k or d_k)
                w = 1.0                          # along axis k for its derivative, output k + 1
                for k in range(4):
                    o = (corner >> k) & 1
                    if out == k + 1:
                        w *= d[k] if o else -d[k]
                    else:
                        w *= s[k] if o else 1.0 - s[k]
                for j in range(3):
                    R[n, out, j] += w * V_flat[row, j]


# ---------------------------------------------------------------- construction from a spec

# type -> (class, required keys, optional keys)
_TYPES = {
    "uniform": (UniformFlow, ("V",), ()),
    "tidal": (TidalFlow, ("V_amp", "period"), ("V_mean", "phase")),
    "linear": (LinearFlow, ("G",), ("V0",)),
    "stagnation": (StagnationFlow, ("a",), ()),
    "vortex": (VortexFlow, ("circulation", "core_radius"), ("center",)),
    "sum": (SumFlow, ("flows",), ()),
    "grid": (GridFlow, ("file",), ()),
}


def make_flow(spec: Mapping[str, Any], base_dir: Path | None = None) -> Flow:
    """Build a flow from ``{type: ..., **params}``; a grid ``file`` is relative to ``base_dir``
    (default: the working directory). Raises ConfigError naming the offending key."""
    return _build(spec, base_dir, "flow")


def load_flow(path: str | Path, name: str = "flow") -> Flow:
    """Build a flow from a YAML file holding one spec mapping (files relative to it); ConfigError names
    ``name`` and the key (a scenario's flow file: ``flow (../flows/x.yaml).V``)."""
    path = Path(path)
    return _build(read_yaml(path, "flow file", name), path.parent, name)


def _build(spec: Any, base_dir: Path | None, name: str) -> Flow:
    if not isinstance(spec, Mapping):
        raise ConfigError(name, f"must be a mapping {{type: ..., ...}}, got {spec!r}")
    known = ", ".join(_TYPES)
    if "type" not in spec:
        raise ConfigError(f"{name}.type", f"required (known types: {known})")
    kind = spec["type"]
    if not isinstance(kind, str) or kind not in _TYPES:
        raise ConfigError(f"{name}.type", f"unknown flow type {kind!r} (known types: {known})")
    cls, required, optional = _TYPES[kind]
    params = {k: v for k, v in spec.items() if k != "type"}
    for k in params:
        if k not in required + optional:
            raise ConfigError(f"{name}.{k}", f"unknown key for a {kind} flow "
                              f"(allowed: {', '.join(('type',) + required + optional)})")
    for k in required:
        if k not in params:
            raise ConfigError(f"{name}.{k}", f"required for a {kind} flow")
    if kind == "sum":
        flows = params["flows"]
        if not isinstance(flows, list):
            raise ConfigError(f"{name}.flows", f"must be a non-empty list of flow specs, got {flows!r}")
        return cls([_build(s, base_dir, f"{name}.flows[{i}]") for i, s in enumerate(flows)], name)
    if kind == "grid":
        return cls.from_file(_grid_path(params["file"], base_dir, f"{name}.file"), f"{name}.file")
    return cls(**params, name=name)


def _grid_path(file: Any, base_dir: Path | None, name: str) -> Path:
    if not isinstance(file, str) or not file:
        raise ConfigError(name, f"must be a file name (.npz), got {file!r}")
    path = Path(file)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if path.suffix != ".npz":
        raise ConfigError(name, f"{str(path)!r}: only .npz grids are supported (NetCDF would need xarray)")
    if not path.is_file():
        raise ConfigError(name, f"grid file {str(path)!r} not found")
    return path
