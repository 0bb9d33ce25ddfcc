"""A logged flight through the full model: the log's water column, its actuators, the replay (MODEL.md M17-M19).

- ``water_column``: the log's CTD in the model's water table (W1-W3): in-situ density and temperature
  averaged in depth bins of ``BIN`` m, the depth of each CTD sample the inverse of W2 at the flight
  computer's pressure at its time (``m_pressure``: the pressure the replay's depth is compared with;
  the CTD's own reads 2.6 % more on ammonite), the deepest bin held below the deepest sample to
  ``DEEPER`` x the deepest depth (a model that sinks faster than the log stays inside the table).
- ``actuators``: the log's battery position b (m), buoyancy drive V (m^3, > 0 buoyant) and rudder
  (rad) as the model's set-points (M17): ``r_px = battery_scale b + battery_offset +
  battery_pressure_trim p``, ``m_b = m_b0 - rho_ref V``, ``delta_r`` = the fin angle less ``rudder_offset``,
  ``mu = 0``. The log's attitude is the body's plus the vehicle's ``attitude_bias`` (M17a).
- ``segments`` / ``replay``: the full model (integrate.Plant, RK4 at most ``DT`` s a step) open loop from
  the log's first submerged sample to the end of its last dive or climb (cut at the record's gaps), or
  restarted from the log's state at each leg or window (M18). The actuators are prescribed, not servoed:
  at each log sample the model's actuator states are set to the mapped log positions (rates zero) and
  held until the next sample, as the flight computer holds them over its cycle. Attitude and heading
  start from the log's, the velocity along the hull axis at the log's measured w; north/east from 0.
- ``replay_outputs``: the model's w (m/s, positive up: -d(zeta)/dt through the same 60 s running mean as
  the log's, like with like), pitch, roll, heading (rad), turn rate (its 60 s running mean) and depth in
  the log's convention (TEOS-10 depth of the model's pressure at the log's latitude) on the log's times.
- ``select``: the samples a ``--fit`` picks (a slice of the dive and climb legs in time order,
  ``files:STEM,...``, or ``deep`` / ``shallow``: below / above half the maximum depth) and the others.
- ``identify``: least squares (scipy, Levenberg-Marquardt) of the replay on the fitted samples: the
  VERTICAL parameters on w and pitch with a weak depth term (SIGMA_DEPTH), from the battery offset at which
  the pitch matches on average (``pitch_matched_offset``), then the LATERAL ones on those and roll and turn
  rate (M19); each with its standard error, and the sensitivity of the fit to the parameters the data
  does not determine (``PROBES``: lift, and with it the lift/drag split). The depth term is a guard rail:
  an open-loop replay has cliffs (a vehicle a little too light surfaces early and its w is 0 from then on,
  a little too heavy and it pitches steeply down out of its water column), and from the Slocum 1000 m file
  without it the search stalled at w RMS 3-10 cm/s in one start and converged in another; with it, it
  converges from both.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import gsw
import numpy as np
from scipy.optimize import least_squares

from . import flightscore
from .errors import ConfigError, NumericalError
from .flow import UniformFlow
from .frames import euler_to_quat, quat_to_euler, quat_to_rot, wrap
from .integrate import Plant
from .model import ACTUATORS, MUDOT, POS, QUAT, RDOT_PX, VEL, state_of
from .params import GliderParams
from .slocum import FlightRecord, split_at_gaps
from .water import Water, gridded

BIN = 5.0                 # m, depth bins of the log's water column
DEEPER = 1.5              # the water table reaches this many times the log's deepest CTD depth
DT = 0.5                  # s, the longest RK4 step of a replay (the roll mode, |lambda| ~2 1/s, needs it)
MIN_PITCH = math.radians(5.0)   # rad; a replay starting nearer level starts moving straight down at the log's w
STILL = UniformFlow([0.0, 0.0, 0.0])   # the replay is through the water: currents move it, not its w or pitch


# ------------------------------------------------------------------ the log's water and actuators

def water_column(record: FlightRecord, g: float) -> Water:
    """The water table of the log's CTD (module docstring): in-situ density (kg/m^3) and temperature
    (deg C) on depths 0, BIN, 2 BIN, ... m, steady and horizontally uniform."""
    ctd = record.ctd
    p = np.interp(ctd.t, record.t, record.pressure)     # the flight computer's (module docstring)
    return ctd_water(p, ctd.density, ctd.temperature, g)


def ctd_water(pressure: np.ndarray, density: np.ndarray, temperature: np.ndarray, g: float) -> Water:
    """The water table of CTD samples (gauge pressure Pa, in-situ density kg/m^3, temperature deg C): density
    and temperature on depths 0, BIN, 2 BIN, ... m (to DEEPER times the deepest sample), steady and uniform."""
    p = np.maximum(pressure, 0.0)
    order = np.argsort(p)
    p, rho, T = p[order], density[order], temperature[order]
    # W2 inverted along the samples: dzeta = dp / (rho g), from the surface at the first sample's density
    inv = 1.0 / (rho * g)
    zeta = np.r_[0.0, np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(p))] + p[0] * inv[0]
    edges = np.arange(0.0, zeta[-1] + BIN, BIN)
    which = np.digitize(zeta, edges) - 1
    filled = np.unique(which)
    centres = np.array([zeta[which == k].mean() for k in filled])
    rho_bins = np.array([rho[which == k].mean() for k in filled])
    T_bins = np.array([T[which == k].mean() for k in filled])
    nodes = np.arange(0.0, DEEPER * zeta[-1] + BIN, BIN)
    shape = (1, 1, 1, nodes.size)
    return gridded(np.zeros(1), np.zeros(1), np.zeros(1), nodes, np.interp(nodes, centres, rho_bins).reshape(shape),
                   np.interp(nodes, centres, T_bins).reshape(shape), g, name="the log's water column")


def actuators(record: FlightRecord, params: GliderParams) -> np.ndarray:
    """Set-points (N,4) [r_px m, mu rad, m_b kg absolute, delta_r rad] of the log's actuators (M17)."""
    ap, vp = params.actuators, params.vehicle
    sp = np.zeros((record.t.size, 4))
    sp[:, 0] = ap.battery_scale * record.battery_position + ap.battery_offset \
        + ap.battery_pressure_trim * record.pressure
    sp[:, 2] = vp.m_b0 - vp.rho * record.buoyancy_drive
    sp[:, 3] = record.rudder - ap.rudder_offset
    return sp


def submerged_span(record: FlightRecord) -> tuple[int, int]:
    """Sample indices (first, last + 1) from the first dive or climb to the end of the last one."""
    legs = [leg for leg in record.legs if leg.kind in flightscore.LEG_KINDS]
    return legs[0].start, legs[-1].stop


def segments(record: FlightRecord, restart: float | None = None) -> list[tuple[int, int]]:
    """The stretches (first, last + 1 sample) each flown from the log's state at its first sample: the
    submerged span cut at the record's gaps (``restart`` None: open loop; no state crosses a gap, slocum.GAP),
    each dive and climb leg (``math.inf``), or each leg cut into windows of ``restart`` s (the last window of a
    leg may be shorter)."""
    if restart is None:
        return split_at_gaps(record.t, [submerged_span(record)])
    out = []
    for leg in (leg for leg in record.legs if leg.kind in flightscore.LEG_KINDS):
        cuts = np.floor((record.t[leg.start:leg.stop] - record.t[leg.start]) / restart)
        starts = leg.start + np.flatnonzero(np.r_[True, np.diff(cuts) > 0])
        out += [(int(a), int(b)) for a, b in zip(starts, np.r_[starts[1:], leg.stop])]
    return out


# ------------------------------------------------------------------ the replay

@dataclass(frozen=True)
class Replay:
    """The model along a log: states (N,20) on the log's times (NaN outside the replayed stretches, and after
    a numerical failure inside one: ``failed`` s, the first, None if none); ``restart`` as ``segments``."""
    record: FlightRecord
    params: GliderParams
    water: Water
    states: np.ndarray
    failed: float | None
    restart: float | None = None


def initial_state(record: FlightRecord, params: GliderParams, water: Water, k: int, sp: np.ndarray) -> np.ndarray:
    """The model's state at log sample k (module docstring): the log's depth (in the table's column),
    attitude, the mapped actuators, and a velocity along the hull axis that gives the log's measured w
    (``u = w / sin(theta)``; straight down at w where the pitch is within MIN_PITCH of level or w and
    the pitch disagree)."""
    roll, pitch, heading = np.array([record.roll[k], record.pitch[k], record.heading[k]]) - params.sensors.attitude_bias
    q = euler_to_quat(roll, pitch, heading)
    w60 = flightscore.measured_w(record)[1][k]
    w60 = w60 if np.isfinite(w60) else 0.0
    s = math.sin(pitch)
    if abs(s) > math.sin(MIN_PITCH) and w60 / s > 0.0:
        v = np.array([w60 / s, 0.0, 0.0])
    else:
        v = quat_to_rot(q).T @ np.array([0.0, 0.0, -w60])
    zeta = float(water.depth(record.pressure[k]))
    return state_of(position=(0.0, 0.0, zeta), q=q, v=v, actuators=sp[k])


def replay(record: FlightRecord, params: GliderParams, water: Water | None = None,
           restart: float | None = None, only: np.ndarray | None = None) -> Replay:
    """The full model driven by the log's actuators in the log's water column (module docstring), open loop
    over the submerged span or restarted from the log's state at each stretch of ``segments(record, restart)``;
    with ``only`` (a sample mask) just as far as its samples need: the stretches that hold some, each to its
    last one."""
    water = water_column(record, params.vehicle.g) if water is None else water
    plant = Plant(params, STILL, water)
    sp = actuators(record, params)
    states = np.full((record.t.size, 20), np.nan)
    failed = []
    for k0, k1 in segments(record, restart):
        if only is not None:
            needed = np.flatnonzero(only[k0:k1])
            if not needed.size:
                continue
            k1 = k0 + int(needed[-1]) + 1
        x = plant.project(initial_state(record, params, water, k0, sp))
        states[k0] = x
        for k in range(k0, k1 - 1):
            span = record.t[k + 1] - record.t[k]
            n = max(1, math.ceil(span / DT - 1e-9))
            x = x.copy()
            x[ACTUATORS] = sp[k]                       # prescribed: the log's positions, held over the cycle
            x[[RDOT_PX, MUDOT]] = 0.0
            try:
                x = plant.step(record.t[k], x, sp[k], span / n, n)
            except NumericalError:
                failed.append(float(record.t[k]))
                break
            states[k + 1] = x
    return Replay(record, params, water, states, failed[0] if failed else None, restart)


def replay_outputs(rep: Replay) -> dict[str, np.ndarray]:
    """The model's w (m/s, up; its 60 s running mean), pitch, roll, heading (rad), turn rate ``heading_rate``
    (rad/s, its 60 s running mean, each replayed stretch differentiated on its own), depth (m, the log's
    convention: TEOS-10 depth of the model's pressure at the log's mean GPS latitude) and zeta (m, the model's
    own) on the log's times."""
    x = rep.states
    ok = np.isfinite(x[:, 0])
    names = ("w", "pitch", "roll", "heading", "heading_rate", "depth", "zeta")
    out = {name: np.full(x.shape[0], np.nan) for name in names}
    if not ok.any():
        return out
    R = quat_to_rot(x[ok, QUAT])
    out["w"][ok] = -np.einsum("nj,nj->n", R[:, 2, :], x[ok, VEL])
    out["w"] = flightscore.running_mean(rep.record.t, out["w"])       # like the log's: its 60 s running mean
    euler = quat_to_euler(x[ok, QUAT]) + rep.params.sensors.attitude_bias      # as the log's attitude sensor reads it
    out["roll"][ok], out["pitch"][ok], out["heading"][ok] = euler[:, 0], euler[:, 1], euler[:, 2]
    for k0, k1 in segments(rep.record, rep.restart):
        flown = k0 + np.flatnonzero(ok[k0:k1])
        out["heading_rate"][flown] = flightscore.heading_rate(rep.record.t[flown], out["heading"][flown])
    out["heading_rate"] = flightscore.running_mean(rep.record.t, out["heading_rate"])
    out["zeta"][ok] = x[ok, POS][:, 2]
    p = rep.water.pressure(out["zeta"][ok])
    out["depth"][ok] = -gsw.z_from_p(np.maximum(p, 0.0) / 1e4, float(np.mean(rep.record.gps_lat)))
    return out


def summary(rep: Replay, mask: np.ndarray | None = None) -> dict:
    """The replay's score (flightscore.score: w against the log's 60 s running mean, pitch, depth), over the
    scored samples (and ``mask``, if given); with the time of a numerical failure if there was one."""
    out = replay_outputs(rep)
    result = flightscore.score(rep.record, out["w"], out["pitch"], out["depth"], mask=mask, roll=out["roll"],
                               rate=out["heading_rate"])
    result["failed_at_s"] = rep.failed
    return result


# ------------------------------------------------------------------ which samples a fit uses

def select(record: FlightRecord, spec: str | None) -> tuple[np.ndarray, np.ndarray, str]:
    """(fit, evaluate) sample masks of a ``--fit`` value and a description: None (every leg, nothing to
    evaluate), a Python slice ``a:b[:c]`` (or an index) over the dive and climb legs in time order, ``files:STEM,...``
    (the legs that start in those files, named without their extension), or ``deep`` / ``shallow`` (the
    samples below / above half the maximum depth); ``evaluate`` is every other sample. ConfigError naming
    --fit if the value is none of these, selects no leg, or selects every leg (none left to evaluate)."""
    legs = [leg for leg in record.legs if leg.kind in flightscore.LEG_KINDS]
    text = ":" if spec is None else str(spec).strip()
    if text in ("deep", "shallow"):
        half = 0.5 * float(record.depth.max())
        fit = record.depth > half if text == "deep" else record.depth <= half
        return fit, ~fit, f"{text}: {'below' if text == 'deep' else 'above'} {half:.1f} m (half the maximum depth)"
    chosen = _files(record, legs, text[len("files:"):]) if text.startswith("files:") else _slice(legs, text, spec)
    if not chosen:
        raise ConfigError("--fit", f"{spec!r} selects none of the {len(legs)} dive and climb legs")
    if spec is not None and len(chosen) == len(legs):
        raise ConfigError("--fit", f"{spec!r} selects every one of the {len(legs)} dive and climb legs, leaving none "
                                   "to evaluate (leave --fit out to fit on all of them)")
    fit = np.zeros(record.t.shape, dtype=bool)
    for leg in chosen:
        fit[leg.start:leg.stop] = True
    names = ", ".join(f"{leg.kind} {legs.index(leg)}" for leg in chosen)
    return fit, ~fit, f"legs [{text}] of the {len(legs)} dive and climb legs ({names})"


def _slice(legs: list, text: str, spec) -> list:
    """The legs of a Python slice or index over ``legs`` (ConfigError naming --fit otherwise)."""
    try:
        parts = [int(s) if s.strip() else None for s in text.split(":")]
        if len(parts) > 3 or (len(parts) == 1 and parts[0] is None):
            raise ValueError
    except ValueError:
        raise ConfigError("--fit", f"must be a slice such as 0:6 over the {len(legs)} dive and climb legs, "
                                   "files:STEM,... or deep or shallow", spec) from None
    if len(parts) == 1:
        if not -len(legs) <= parts[0] < len(legs):
            raise ConfigError("--fit", f"leg {parts[0]} is not among the {len(legs)} dive and climb legs")
        return [legs[parts[0]]]
    if len(parts) == 3 and parts[2] == 0:
        raise ConfigError("--fit", "the slice step must not be 0", spec)
    return legs[slice(*parts)]


def _files(record: FlightRecord, legs: list, stems: str) -> list:
    """The legs that start in the engineering files ``stems`` (comma-separated names without extension)."""
    wanted = [s.strip() for s in stems.split(",") if s.strip()]
    known = [stem for stem, _, _ in record.file_spans]
    unknown = [s for s in wanted if s not in known]
    if not wanted or unknown:
        raise ConfigError("--fit", f"files:{stems} names no file of this record with flight data ("
                                   f"{', '.join(unknown) or 'none named'}; the files: {', '.join(known)})")
    spans = [(a, b) for stem, a, b in record.file_spans if stem in wanted]
    return [leg for leg in legs if any(a <= leg.t0 <= b for a, b in spans)]


# ------------------------------------------------------------------ identification

# name: (typical step of the search); a key of the parameters file, or a vector's component (COMPONENTS)
VERTICAL = {"K_D0": 0.5, "mbar": 0.05, "hull_compressibility": 1e-10, "r_b_x": 0.05, "battery_scale": 0.2,
            "battery_offset": 1e-3, "K_M": 20.0, "battery_pressure_trim": 1e-10}      # fitted on w and pitch
LATERAL = {"r_rb_y": 1e-3, "roll_bias": 0.01, "rudder_offset": 0.01, "K_MR_delta": 1.0}  # ... and roll, turn rate
FITTABLE = {**VERTICAL, **LATERAL}
# the engine's arm along b1, the hull CM's along b2, the attitude sensor's roll bias
COMPONENTS = {"r_b_x": ("r_b", 0), "r_rb_y": ("r_rb", 1), "roll_bias": ("attitude_bias", 0)}
PROBES = {"K_L": 20.0, "K_D": 5.0}      # lift and the alpha^2 drag: not fitted; how well would the data fix them?
SIGMA_W = 0.01                          # m/s: a w residual of 1 cm/s weighs as ...
SIGMA_PITCH = math.radians(1.0)         # ... a pitch residual of 1 deg
SIGMA_DEPTH = 10.0                      # m: ... and a depth residual of 10 m (the search's guard rail, see identify)
SIGMA_ROLL = math.radians(1.0)          # rad: a roll residual of 1 deg weighs as ...
SIGMA_RATE = math.radians(0.1)          # rad/s: ... a turn-rate residual of 0.1 deg/s (both 60 s means)
MAX_NFEV = 60                           # residual evaluations (replays) of each search: ~25 s on the shipped log
STEP = 0.01                             # LM starts within 100 x_scale = 1 typical step (FITTABLE) of the base
FAILED = 100.0                          # residual of a sample after a numerical failure (100 cm/s: far off)
OFFSET_STEP = 1e-3                      # m: the battery-offset start's first secant step (about 1 deg of pitch)
OFFSET_TOLERANCE = math.radians(0.2)    # rad: the start's mean pitch error, at most
OFFSET_ITERATIONS = 6                   # secant steps of the start, at most ...
OFFSET_MAX_STEP = 0.01                  # m: ... each at most this long (about 10 deg of pitch)


def get_parameter(params: GliderParams, name: str) -> float:
    """The value of a fitted parameter (FITTABLE, PROBES) in a parameter set."""
    if name in COMPONENTS:
        key, i = COMPONENTS[name]
        return float(params.flat()[key][i])
    return float(params.flat()[name])


def with_parameters(params: GliderParams, values: dict[str, float]) -> GliderParams:
    """A copy with fitted parameters set (a COMPONENTS name sets that component of its vector)."""
    overrides = {k: v for k, v in values.items() if k not in COMPONENTS}
    for name in COMPONENTS.keys() & values.keys():
        key, i = COMPONENTS[name]
        vector = list(overrides.get(key, params.flat()[key]))
        vector[i] = values[name]
        overrides[key] = vector
    return params.replace(overrides)


def residuals(record: FlightRecord, params: GliderParams, water: Water, keep: np.ndarray,
              restart: float | None = None, lateral: bool = False) -> np.ndarray:
    """Weighted residuals of a replay (open loop, or restarted: ``replay``) over the samples ``keep``:
    [w / SIGMA_W, pitch / SIGMA_PITCH, depth / SIGMA_DEPTH] (w: both 60 s running means), and with
    ``lateral`` also [roll / SIGMA_ROLL, turn rate / SIGMA_RATE] (both turn rates 60 s running means);
    FAILED where the replay stopped."""
    out = replay_outputs(replay(record, params, water, restart, only=_reach(record, keep)))
    parts = ((out["w"] - flightscore.measured_w(record)[1]) / SIGMA_W,
             wrap(out["pitch"] - record.pitch) / SIGMA_PITCH, (out["depth"] - record.depth) / SIGMA_DEPTH)
    if lateral:
        parts += (wrap(out["roll"] - record.roll) / SIGMA_ROLL,
                  (out["heading_rate"] - flightscore.measured_heading_rate(record)) / SIGMA_RATE)
    r = np.concatenate([part[keep] for part in parts])
    return np.where(np.isfinite(r), r, FAILED)


def _reach(record: FlightRecord, keep: np.ndarray) -> np.ndarray:
    """The samples a replay scored on ``keep`` needs: those within the running mean's half window of one, and the
    sample after each (the turn rate's central difference)."""
    reach = flightscore.running_mean(record.t, keep.astype(float)) > 0.0
    reach[1:] |= reach[:-1]
    return reach


def mean_pitch_error(record: FlightRecord, params: GliderParams, water: Water, keep: np.ndarray) -> float:
    """The leg-restarted replay's mean pitch minus the log's over the samples ``keep`` (rad; NaN if none)."""
    pitch = replay_outputs(replay(record, params, water, math.inf, only=_reach(record, keep)))["pitch"]
    error = wrap(pitch - record.pitch)[keep]
    return float(np.mean(error[np.isfinite(error)])) if np.isfinite(error).any() else math.nan


def pitch_matched_offset(record: FlightRecord, params: GliderParams, water: Water, keep: np.ndarray) -> float:
    """The battery offset o_b (m, M17) at which the leg-restarted replay pitches as the log does on average over
    ``keep`` (secant steps from the base's, within OFFSET_TOLERANCE): the start of the least squares. A constant
    moment about the pitch axis shifts the pitch of both legs; from a start that is 10 deg off the search stops
    in a local minimum where the lift and the buoyancy make up for it (docs/real_flights.md). The base's offset
    if the replay has no pitch there."""
    def error(offset):
        return mean_pitch_error(record, with_parameters(params, {"battery_offset": offset}), water, keep)

    o0 = get_parameter(params, "battery_offset")
    e0 = error(o0)
    if not np.isfinite(e0) or abs(e0) < OFFSET_TOLERANCE:
        return o0
    best = (abs(e0), o0)
    o1 = o0 + OFFSET_STEP
    for _ in range(OFFSET_ITERATIONS):
        e1 = error(o1)
        if not np.isfinite(e1):
            break
        best = min(best, (abs(e1), o1))
        if abs(e1) < OFFSET_TOLERANCE or e1 == e0:
            break
        step = float(np.clip(-e1 * (o1 - o0) / (e1 - e0), -OFFSET_MAX_STEP, OFFSET_MAX_STEP))
        o0, e0, o1 = o1, e1, o1 + step
    return best[1]


@dataclass(frozen=True)
class Identified:
    """The result of ``identify``: the parameter set, each fitted parameter's value and standard error, the
    scaled Jacobian's singular values, and the probes' standard errors had they been fitted too."""
    params: GliderParams
    values: dict[str, float]
    std: dict[str, float]
    singular_values: list[float]
    probes: dict[str, dict[str, float]]
    cost: float
    nfev: int
    samples: int


def _std(J: np.ndarray, r: np.ndarray, scales: np.ndarray, n_eff: float) -> np.ndarray:
    """Standard errors of the parameters (in their units) from the Jacobian J (in scaled units) and the n
    residuals r of which n_eff are independent: (n / n_eff) s^2 (J^T J)^-1 with the residual variance
    s^2 = sum r^2 / (n - p n / n_eff), i.e. sum r^2 / (n_eff - p) (J^T J)^-1, pseudo-inverted (an
    undetermined direction gives a huge std, not an error)."""
    s2 = float(r @ r) / max(n_eff - J.shape[1], 1.0)
    cov = np.linalg.pinv(J.T @ J, rcond=1e-15) * s2
    return np.sqrt(np.maximum(np.diag(cov), 0.0)) * scales


def check_fit_names(names: list[str]) -> None:
    """ConfigError (``--parameters``) unless ``names`` are one or more of FITTABLE, each once."""
    unknown = [n for n in names if n not in FITTABLE]
    if not names or len(set(names)) != len(names):
        raise ConfigError("--parameters", f"must name each parameter to fit once, at least one (fittable: "
                          f"{', '.join(FITTABLE)})", names, fmt="")
    if unknown:
        raise ConfigError("--parameters", f"cannot fit {', '.join(unknown)} (fittable: {', '.join(FITTABLE)})")


@dataclass(frozen=True)
class _Search:
    """One least-squares search: the parameters, their values and standard errors, its Jacobian (scaled units)
    at the solution."""
    params: GliderParams
    values: dict[str, float]
    std: dict[str, float]
    jac: np.ndarray
    cost: float
    nfev: int


def _search(record: FlightRecord, base: GliderParams, names: list[str], water: Water, keep: np.ndarray,
            max_nfev: int, restart: float | None, lateral: bool, n_eff_per_residual: float) -> _Search:
    """Levenberg-Marquardt on ``residuals`` (vertical or lateral) for ``names`` from ``base``."""
    x0 = np.array([get_parameter(base, n) for n in names])
    scales = np.array([FITTABLE[n] for n in names])

    def params_at(z):
        return with_parameters(base, dict(zip(names, x0 + z * scales)))

    def fun(z):
        try:
            return residuals(record, params_at(z), water, keep, restart, lateral)
        except ConfigError:            # a step outside a parameter's range: far off, not an error
            return np.full((5 if lateral else 3) * int(keep.sum()), FAILED)

    # Levenberg-Marquardt: trust-region reflective stalls on this problem (xtol after ~20 replays, w RMS 4-7 cm/s)
    sol = least_squares(fun, np.zeros(len(names)), method="lm", diff_step=1e-3, x_scale=STEP, max_nfev=max_nfev)
    std = _std(sol.jac, sol.fun, scales, sol.fun.size * n_eff_per_residual)
    return _Search(params_at(sol.x), {n: float(v) for n, v in zip(names, x0 + sol.x * scales)},
                   {n: float(e) for n, e in zip(names, std)}, sol.jac, float(sol.cost), int(sol.nfev))


def identify(record: FlightRecord, base: GliderParams, names: list[str], fit: np.ndarray,
             max_nfev: int = MAX_NFEV, restart: float | None = None) -> Identified:
    """Least squares of the replay on the samples ``fit`` (and flightscore's mask) for the parameters ``names``
    (FITTABLE), from ``base``, in two searches: the VERTICAL ones on w, pitch and depth (from the battery offset
    at which the pitch matches on average, ``pitch_matched_offset``), then the LATERAL ones on those and the
    roll and turn rate, with the vertical ones fixed. The residuals are correlated over the 60 s running mean: the standard
    errors count one independent sample per window (n_eff = n dt / WINDOW)."""
    check_fit_names(names)
    keep = fit & flightscore.sample_mask(record)
    if keep.sum() < 2 * len(names):
        raise ConfigError("--fit", f"{int(keep.sum())} scored samples to fit {len(names)} parameters on")
    water = water_column(record, base.vehicle.g)
    per_residual = float(np.median(np.diff(record.t))) / flightscore.WINDOW
    vertical, lateral = [n for n in names if n in VERTICAL], [n for n in names if n in LATERAL]
    if "battery_offset" in vertical:
        base = with_parameters(base, {"battery_offset": pitch_matched_offset(record, base, water, keep)})
    searches = []
    params = base
    for group, is_lateral in ((vertical, False), (lateral, True)):
        if group:
            searches.append(_search(record, params, group, water, keep, max_nfev, restart, is_lateral, per_residual))
            params = searches[-1].params
    # the probes: the vertical Jacobian with their columns added, by one forward difference each
    at = residuals(record, params, water, keep, restart)
    jac = searches[0].jac if vertical else np.zeros((at.size, 0))
    probe_cols = [residuals(record, with_parameters(params, {name: get_parameter(params, name) + step}), water, keep,
                            restart) - at for name, step in PROBES.items()]       # one step: one scaled unit
    J_all = np.column_stack([jac] + probe_cols)
    std_all = _std(J_all, at, np.r_[[FITTABLE[n] for n in vertical], list(PROBES.values())], at.size * per_residual)
    probes = {name: {"value": get_parameter(params, name), "std_if_fitted": float(e)}
              for name, e in zip(PROBES, std_all[len(vertical):])}
    return Identified(params, {n: v for s in searches for n, v in s.values.items()},
                      {n: e for s in searches for n, e in s.std.items()},
                      [float(v) for v in np.linalg.svd(J_all, compute_uv=False)], probes,
                      sum(s.cost for s in searches), sum(s.nfev for s in searches), int(keep.sum()))
