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
    netcdf      {file, origin, time_origin, variables}   an ocean model's current, CF NetCDF (oceandata.py):
                                                    trilinear in space, linear in time (GridFlow)

Keys are refused if unknown; a bad value raises ``ConfigError`` naming it
(``flow.V0``, ``flow.flows[1].period``, ...).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from glider_sim.jit import njit
from glider_sim.errors import ConfigError, OutsideDomain
from glider_sim.checks import as_float, as_matrix3, as_real_array, as_vector, check_positive, check_range, read_yaml


MAX_SPEED = 10.0                # m/s, any component of a flow velocity (ocean currents reach ~3 m/s)
MAX_GRADIENT = 1.0              # 1/s, any entry of a flow gradient (and the stagnation rate a)
MIN_CORE_RADIUS = 1.0           # m: a vortex narrower than a glider is outside a model that samples the flow at its CB
MIN_PERIOD, MAX_PERIOD = 1.0, 1e9   # s, of a tidal flow
MAX_EXTENT = 2e7                # m: coordinates, grid axes and vortex sizes (half the Earth's circumference)
MAX_TIME = 1e9                  # s: a grid's time axis, either side of t = 0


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
        integrates a step in one compiled call), else None. The arrays may be the flow's own: read them only."""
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
        self._affine = (self.V, np.zeros(3), np.zeros((3, 3)))      # steady: the same at every time

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        return FlowSample(_filled(n, self.V), np.zeros((n, 3)), np.zeros((n, 3, 3)))

    def affine(self, t: float):
        return self._affine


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
        self._affine = (self.V0, np.zeros(3), self.G)               # steady: the same at every time

    def sample(self, X, t) -> FlowSample:
        n = len(X)
        return FlowSample(X @ self._GT + self.V0, np.zeros((n, 3)), _filled(n, self.G))

    def affine(self, t: float):
        return self._affine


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
        total = None
        for f in self.flows:
            part = f.affine(t)
            if part is None:
                return None
            total = part if total is None else (total[0] + part[0], total[1] + part[1], total[2] + part[2])
        return total


def _velocity(name: str, value: Any) -> np.ndarray:
    """A flow velocity (NED, m/s): 3 finite numbers, each within +-MAX_SPEED."""
    V = as_vector(name, value)
    check_range(name, V, -MAX_SPEED, MAX_SPEED, "m/s")
    return V


def _axis(name: str, key: str, a: Any) -> np.ndarray:
    """A 1-D strictly increasing finite axis of at least 2 points, within +-MAX_EXTENT m (t: +-MAX_TIME s)."""
    a = np.ascontiguousarray(as_real_array(name, a, f"array '{key}'", finite=False))
    if a.ndim != 1 or a.size < 2 or not np.all(np.isfinite(a)) or not np.all(np.diff(a) > 0):
        raise ConfigError(name, f"array '{key}' must be 1-D, finite, strictly increasing, "
                          f"with at least 2 points (got shape {a.shape})")
    bound = MAX_TIME if key == "t" else MAX_EXTENT
    check_range(name, a, -bound, bound, f"(axis '{key}', {'s' if key == 't' else 'm'})")
    return a


# where a point lies outside axis k: (k, 0) before its first node, (k, 1) beyond its last
_BEYOND = {(0, 0): "before its first time", (0, 1): "after its last time", (1, 0): "south of it",
           (1, 1): "north of it", (2, 0): "west of it", (2, 1): "east of it", (3, 1): "deeper than its deepest level"}
_MISSING = 9                    # status of a point whose cell has a missing value (NaN: land, below the sea floor)


class GridInterpolant:
    """A gridded field of C components, linear along each of the axes t, xi, eta, zeta (quadrilinear), with
    the exact derivatives of that interpolant (constant within a cell, jumping across cell faces).

    Axes ``xi, eta, zeta`` (m, NED) and optionally ``t`` (s) 1-D strictly increasing (not necessarily evenly
    spaced); ``F`` is (nt, nxi, neta, nzeta, C) with ``t``, or (nxi, neta, nzeta, C) for a steady field. NaN
    entries are missing values (land, below the sea floor). Above the shallowest level (zeta < zeta[0]: the
    surface layer up to the surface, and the hull of a surfacing glider) the field is held at that level, its
    zeta-derivative zero; a steady field holds at every time. Anywhere else outside the axes, or in a cell with
    a missing value at one of its 16 corners, sampling raises OutsideDomain (one line naming ``name``).
    """

    def __init__(self, xi, eta, zeta, F, t=None, name: str = "flow"):
        self.name = name
        self.xi, self.eta, self.zeta = (_axis(name, k, a) for k, a in (("xi", xi), ("eta", eta), ("zeta", zeta)))
        nxi, neta, nzeta = len(self.xi), len(self.eta), len(self.zeta)
        F = as_real_array(name, F, "the field", finite=False)
        steady = t is None
        if steady:
            self.t = np.array([0.0, 1.0])   # a steady field: both time corners read the one slice
            shape = (nxi, neta, nzeta)
        else:
            self.t = _axis(name, "t", t)
            shape = (len(self.t), nxi, neta, nzeta)
        if F.ndim != len(shape) + 1 or F.shape[:-1] != shape:
            raise ConfigError(name, f"the field must have shape {'(nxi, neta, nzeta, C)' if steady else '(nt, nxi, neta, nzeta, C)'}"
                              f" = {shape + ('C',)}", F.shape)
        if np.isinf(F).any():
            raise ConfigError(name, "the field contains infinite values")
        self.F = F
        self.axes = (self.t, self.xi, self.eta, self.zeta)
        self._F_flat = np.ascontiguousarray(F.reshape(-1, F.shape[-1]))
        self._stride = np.array([0 if steady else nxi * neta * nzeta, neta * nzeta, nzeta, 1])   # rows of _F_flat
        self._clamp = np.array([[steady, steady], [False, False], [False, False], [True, False]])

    def __call__(self, X: np.ndarray, t) -> np.ndarray:
        """(N, 5, C): the field and its derivatives d/dt, d/dxi, d/deta, d/dzeta at points X (N, 3) NED m,
        time t s (one, or (N,)); OutsideDomain at a point outside the domain or with a missing value."""
        n = len(X)
        Q = np.empty((n, 4))                     # coordinates (t, xi, eta, zeta) per point
        Q[:, 0] = t
        Q[:, 1:] = X
        R = np.empty((n, 5, self._F_flat.shape[1]))
        k, status = _quadrilinear(Q, self.axes, self._F_flat, self._stride, self._clamp, R)
        if status:
            self._refuse(Q[k], status)
        return R

    def _refuse(self, q: np.ndarray, s: int):
        """OutsideDomain for the point q = (t, xi, eta, zeta) of status s (_quadrilinear)."""
        where = (f"at t = {q[0]:.3f} s the glider at [xi, eta, zeta] = "
                 f"[{q[1]:.6g}, {q[2]:.6g}, {q[3]:.6g}] m (NED)")
        if s == _MISSING:
            raise OutsideDomain(f"{self.name}: {where} is in a cell where the file has no value (a missing value: "
                                "land or below the sea floor)")
        axis, end = divmod(s - 1, 2)
        a = self.axes[axis]
        label = ("t", "xi (north)", "eta (east)", "zeta (down)")[axis]
        raise OutsideDomain(f"{self.name}: {where} is outside the file's domain, {_BEYOND[axis, end]} "
                            f"({label} spans [{a[0]:.6g}, {a[-1]:.6g}] {'s' if axis == 0 else 'm'})")


@njit
def _quadrilinear(Q, axes, F_flat, stride, clamp, R):
    """The interpolant (linear along each of the 4 axes t, xi, eta, zeta) at points Q (N,4) and its
    derivatives along the axes: R[n] = [F, dF/dt, dF/dxi, dF/deta, dF/dzeta] (5,C). Where axis k clamps
    (clamp[k, 0] before its first node, clamp[k, 1] beyond its last) the coordinate is held at the node and
    its derivative is zero. Returns (n, status) of the first point outside the domain, status = 1 + 2k + end
    outside axis k where it does not clamp, 9 for a non-finite result (a missing value at a corner); (0, 0)
    when all are inside. A non-finite point (a blown-up state) gives NaN, inside."""
    s, d = np.empty(4), np.empty(4)
    status = 0
    for n in range(Q.shape[0]):
        if not (math.isfinite(Q[n, 0]) and math.isfinite(Q[n, 1]) and math.isfinite(Q[n, 2])
                and math.isfinite(Q[n, 3])):
            R[n] = np.nan
            continue
        base = 0
        for k in range(4):
            a = axes[k]
            i = min(max(np.searchsorted(a, Q[n, k], side="right") - 1, 0), len(a) - 2)   # the cell
            q = min(max(Q[n, k], a[0]), a[-1])                         # clamped to the grid
            if q != Q[n, k]:
                end = 0 if Q[n, k] < a[0] else 1
                if not clamp[k, end] and status == 0:
                    status = 1 + 2 * k + end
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
                for j in range(F_flat.shape[1]):
                    R[n, out, j] += w * F_flat[row, j]
        if status == 0 and not math.isfinite(R[n].sum()):        # NaN at a corner spreads to every output
            status = _MISSING
        if status:
            return n, status
    return 0, 0


class GridFlow(Flow):
    """Gridded flow V (NED, m/s), quadrilinear (GridInterpolant, its domain rules) with the interpolant's
    exact gradient G_ij = dV_i/dX_j and time derivative; ``V`` is (nt, nxi, neta, nzeta, 3) with ``t`` or
    (nxi, neta, nzeta, 3) steady. Built from a CF NetCDF file by ``make_flow({type: netcdf, ...})``."""

    def __init__(self, xi, eta, zeta, V, t=None, name: str = "flow"):
        self.interpolant = GridInterpolant(xi, eta, zeta, V, t, name)
        if self.interpolant.F.shape[-1] != 3:
            raise ConfigError(name, "the velocity must have 3 components (NED)", self.interpolant.F.shape[-1])
        check_range(name, self.interpolant.F, -MAX_SPEED, MAX_SPEED, "m/s (the velocity)")
        self.t, self.xi, self.eta, self.zeta = self.interpolant.axes
        self.V = self.interpolant.F

    def sample(self, X, t) -> FlowSample:
        R = self.interpolant(X, t)
        return FlowSample(R[:, 0], R[:, 1], R[:, 2:].transpose(0, 2, 1))  # G_ij = dV_i/dX_j


# ---------------------------------------------------------------- construction from a spec

# type -> (class, required keys, optional keys)
_TYPES = {
    "uniform": (UniformFlow, ("V",), ()),
    "tidal": (TidalFlow, ("V_amp", "period"), ("V_mean", "phase")),
    "linear": (LinearFlow, ("G",), ("V0",)),
    "stagnation": (StagnationFlow, ("a",), ()),
    "vortex": (VortexFlow, ("circulation", "core_radius"), ("center",)),
    "sum": (SumFlow, ("flows",), ()),
    "netcdf": (GridFlow, ("file",), ("origin", "time_origin", "variables")),
}


def make_flow(spec: Mapping[str, Any], base_dir: Path | None = None) -> Flow:
    """Build a flow from ``{type: ..., **params}``; a NetCDF ``file`` is relative to ``base_dir``
    (default: the working directory). Raises ConfigError naming the offending key."""
    return _build(spec, base_dir, "flow")


def load_flow(path: str | Path, name: str = "flow") -> Flow:
    """Build a flow from a YAML file holding one spec mapping (files relative to it); ConfigError names
    ``name`` and the key (a scenario's flow file: ``flow (../flows/x.yaml).V``)."""
    path = Path(path)
    return _build(read_yaml(path, "flow file", name), path.parent, name)


def _build(spec: Any, base_dir: Path | None, name: str) -> Flow:
    if not isinstance(spec, Mapping):
        raise ConfigError(name, "must be a mapping {type: ..., ...}", spec)
    known = ", ".join(_TYPES)
    if "type" not in spec:
        raise ConfigError(f"{name}.type", f"required (known types: {known})")
    kind = spec["type"]
    if not isinstance(kind, str) or kind not in _TYPES:
        retired = (" (.npz grids are retired: write the arrays as NetCDF with glider_sim.oceandata.write_netcdf)"
                   if kind == "grid" else "")
        raise ConfigError(f"{name}.type", f"unknown flow type {kind!r} (known types: {known}){retired}")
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
            raise ConfigError(f"{name}.flows", "must be a non-empty list of flow specs", flows)
        return cls([_build(s, base_dir, f"{name}.flows[{i}]") for i, s in enumerate(flows)], name)
    if kind == "netcdf":
        from glider_sim.oceandata import read_current      # xarray is imported only for a NetCDF file
        grid = read_current(spec, base_dir, name)
        return cls(grid.xi, grid.eta, grid.zeta, grid.fields["V"], grid.t, f"{name}.file")
    return cls(**params, name=name)
