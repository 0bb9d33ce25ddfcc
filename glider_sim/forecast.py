"""Where a deployed glider will surface (docs/forecast.md): its own Slocum mission flown by the simulation from
its last surface fix in its logs, in a current from those logs (F1, F2) or a flow file, an ensemble over the
current's and the flight's uncertainty (F3; the flight's error measured on the dives before the start, F3a),
the region that holds its surfacings (F4), and the hindcast against the fixes the logs hold after the start
(F5).

Times are UNIX s (UTC), positions deg (WGS84) or m (north, east) of the start fix, currents m/s (north, east).
Nothing in the logs after the start is used but for the hindcast.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from .errors import ConfigError
from .geodesy import geodetic_from_local, local_from_geodetic
from .slocum import SurfaceLog, Surfacing

# tidal constituents, s, in the order of their usual strength (the history's fit takes them in this order)
TIDES = {"M2": 12.4206012 * 3600.0, "S2": 12.0 * 3600.0, "K1": 23.9344696 * 3600.0, "O1": 25.8193417 * 3600.0}
DAC_STD = 0.15           # m/s per component: how far the next hours' mean current is from the last one (F2)
PRIOR_WEIGHT = 2.0       # ... counted as this many observed changes beside those the logs hold
DIVE_LAG = 1800.0        # s: two depth-averaged currents this far apart are from different dives
HISTORY_MIN = 3          # depth-averaged currents, at least, for the history's fit
FLIGHT_STD = 0.03        # m/s per component: the flight's error through the water, assumed (F3a) ...
FLIGHT_PRIOR_WEIGHT = 2.0   # ... counted as this many dives beside those measured before the start
PAST_DIVES = 3           # the dives before the start hindcast for the flight's error, at most (the latest)
PAST_DIVE_HOURS = 24.0   # h: a longer "dive" between two surfacings is a gap in the logs, not hindcast
WATER_DEPTH_WINDOW = 3600.0   # s before the start whose altimeter water depths give the sea floor
P95 = float(chi2.ppf(0.95, 2))   # the 95 % ellipse of a 2-D normal: d^2 <= P95 (Mahalanobis)
ELLIPSE_POINTS = 36      # vertices of a region's outline


@dataclass(frozen=True)
class Start:
    """The glider at the start (F1): its last surface fix at or before the asked time, the time since the
    surfacing it is at began (the surfacing timer; from the logs' first record, ``timer_known`` false, when
    they begin at that surfacing), its last depth-averaged current, the waypoint it steers to (deg; None if the
    logs do not say) and the water depth under it (m; None if not logged)."""
    time: float
    latitude: float
    longitude: float
    surfaced_ago: float
    timer_known: bool
    current: np.ndarray
    waypoint: tuple[float, float] | None
    water_depth: float | None


def start_of(log: SurfaceLog, at: float | None) -> Start:
    """The start (F1) at UNIX time ``at`` (None: the logs' last fix); ConfigError for a time outside the logs or
    no surface fix at or before it."""
    t_end = float(log.t[-1])
    if at is None:
        at = t_end
    if not log.t[0] <= at <= t_end:
        raise ConfigError("--start", f"must lie within the logs ({iso(log.t[0])} to {iso(t_end)})", iso(at))
    before = [s for s in log.surfacings if s.t_first <= at]
    if not before:
        raise ConfigError("--start", f"the logs hold no surface fix at or before {iso(at)} (their first "
                          f"surfacing: {iso(log.surfacings[0].t_first) if log.surfacings else 'none'})")
    s = before[-1]
    k = np.flatnonzero((log.fix_t >= s.t_first) & (log.fix_t <= min(at, s.t_last)))[-1]
    t0 = float(log.fix_t[k])
    dac = np.flatnonzero(log.current_t <= t0)
    current = log.current_ned[dac[-1]] if dac.size else np.zeros(2)
    wpt = np.flatnonzero(log.waypoint_t <= t0)
    waypoint = (float(log.waypoint_lat[wpt[-1]]), float(log.waypoint_lon[wpt[-1]])) if wpt.size else None
    recent = (log.water_depth_t <= t0) & (log.water_depth_t >= t0 - WATER_DEPTH_WINDOW) & (log.water_depth > 0)
    depth = float(np.median(log.water_depth[recent])) if recent.any() else None
    known = s.t_begin < s.t_first              # a climb to it in the logs
    begin = s.t_begin if known else float(log.t[0])
    return Start(t0, float(log.fix_lat[k]), float(log.fix_lon[k]), t0 - begin, known, np.asarray(current, float),
                 waypoint, depth)


def later_surfacings(log: SurfaceLog, start: Start) -> list[Surfacing]:
    """The surfacings of the logs after the start's (the hindcast's truth, F5)."""
    return [s for s in log.surfacings if s.t_first > start.time]


# ------------------------------------------------------------------ the current (F2)

@dataclass(frozen=True)
class Current:
    """A current for the forecast: a flow spec (scenario form, time 0 at the start), the standard deviation
    (m/s) of its depth average over the forecast per component (north, east), and what it is, in words."""
    flow: dict | str
    std: np.ndarray
    note: str


def dac_current(log: SurfaceLog, start: Start) -> Current:
    """The last depth-averaged current the glider reported, held for the whole forecast (F2 dac), with the
    spread of its change from one surfacing to the next in the logs before the start (pairs at least
    DIVE_LAG apart), pooled with DAC_STD as PRIOR_WEIGHT samples."""
    n, e = start.current
    before = log.current_t <= start.time
    t, v = log.current_t[before], log.current_ned[before]
    changes = [v[j] - v[i] for i, j in zip(range(len(t)), range(1, len(t))) if t[j] - t[i] >= DIVE_LAG]
    squares = np.sum(np.square(changes), axis=0) if changes else np.zeros(2)
    std = np.sqrt((squares + PRIOR_WEIGHT * DAC_STD ** 2) / (len(changes) + PRIOR_WEIGHT))
    return Current({"type": "uniform", "V": [float(n), float(e), 0.0]}, std,
                   f"the last depth-averaged current ({n:+.3f} N, {e:+.3f} E m/s), +- {std[0]:.3f} N, {std[1]:.3f} "
                   f"E m/s (its change over {len(changes)} dive(s) in the logs, and {DAC_STD:g} m/s as "
                   f"{PRIOR_WEIGHT:g})")


def tides_resolved(span: float, count: int) -> list[str]:
    """The tides a history of ``count`` currents over ``span`` s resolves, in TIDES' order: each whose period and
    whose beat with every one taken before the span covers (Rayleigh), with two unknowns per tide and
    component and one for the mean, and 2 more currents for the residual."""
    out = []
    for name, period in TIDES.items():                 # in the order of their usual strength
        needed = max([period] + [1.0 / abs(1.0 / period - 1.0 / TIDES[o]) for o in out])
        if span >= needed and count >= 1 + 2 * (len(out) + 1) + 2:
            out.append(name)
    return out


def history_current(log: SurfaceLog, start: Start, hours: float) -> Current:
    """A mean and the tides the history resolves, fitted by least squares to every depth-averaged current
    before the start (F2 history); its standard deviation over the forecast from the residual and the fit's
    covariance. ConfigError with fewer than HISTORY_MIN currents."""
    before = log.current_t <= start.time
    t, v = log.current_t[before], log.current_ned[before]
    if t.size < HISTORY_MIN:
        raise ConfigError("--current history", f"needs at least {HISTORY_MIN} depth-averaged currents before the "
                          f"start, the logs hold {t.size}: use --current dac or a flow file")
    tides = tides_resolved(float(t[-1] - t[0]), t.size)
    omegas = [2.0 * math.pi / TIDES[name] for name in tides]

    def design(tt):
        tau = np.asarray(tt, dtype=float) - start.time
        return np.column_stack([np.ones_like(tau)] + [f(w * tau) for w in omegas for f in (np.sin, np.cos)])

    A = design(t)
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    dof = t.size - A.shape[1]
    residual = v - A @ coef
    sigma = np.sqrt((residual ** 2).sum(axis=0) / dof) if dof > 0 else np.full(2, DAC_STD)
    sigma = np.maximum(sigma, 0.01)                         # no tighter than the currents are measured
    window = design(np.linspace(start.time, start.time + hours * 3600.0, 50)).mean(axis=0)
    cov = np.linalg.pinv(A.T @ A)
    std = np.sqrt(sigma ** 2 * (1.0 + window @ cov @ window))
    flows = [{"type": "uniform", "V": [float(coef[0, 0]), float(coef[0, 1]), 0.0]}]
    for k, (name, w) in enumerate(zip(tides, omegas)):
        for axis in (0, 1):
            a, b = coef[1 + 2 * k, axis], coef[2 + 2 * k, axis]      # a sin + b cos = amp sin(w tau + phase)
            amp = [0.0, 0.0, 0.0]
            amp[axis] = float(math.hypot(a, b))
            flows.append({"type": "tidal", "V_amp": amp, "period": TIDES[name], "phase": float(math.atan2(b, a))})
    span_h = (t[-1] - t[0]) / 3600.0
    fitted = ("the mean and " + ", ".join(tides)) if tides else "the mean only"
    note = (f"{fitted} of {t.size} depth-averaged currents over {span_h:.1f} h, +- {std[0]:.3f} N, {std[1]:.3f} E m/s")
    if not tides:
        note += f" (the history is too short for a tide: M2 needs {TIDES['M2'] / 3600:.1f} h and 7 currents)"
    return Current({"type": "sum", "flows": flows}, std, note)


def reported_at(log: SurfaceLog, end: Surfacing) -> int | None:
    """The index of the depth-averaged current the glider reported during the surfacing ``end`` (None: none)."""
    k = np.flatnonzero((log.current_t >= end.t_first) & (log.current_t <= end.t_last))
    return int(k[0]) if k.size else None


def true_current(log: SurfaceLog, end: Surfacing) -> Current:
    """A uniform flow of the depth-averaged current the glider reported at the surfacing ``end``: the true
    current of the dive before it (F3a); ConfigError if it reported none there."""
    k = reported_at(log, end)
    if k is None:
        raise ConfigError("logs", f"no depth-averaged current reported at the surfacing of {iso(end.t_first)}")
    n, e = log.current_ned[k]
    return Current({"type": "uniform", "V": [float(n), float(e), 0.0]}, np.zeros(2),
                   f"the true current: the end surfacing's depth-averaged current ({n:+.3f} N, {e:+.3f} E m/s)")


# ------------------------------------------------------------------ the flight's error (F3a)

def past_dives(log: SurfaceLog, start: Start) -> list[tuple[Surfacing, Surfacing]]:
    """The dives before the start whose end surfacing reported its depth-averaged current by the start (the
    latest PAST_DIVES, none longer than PAST_DIVE_HOURS): each from its start surfacing (begin) to the next
    one (end)."""
    pairs = [(begin, end) for begin, end in zip(log.surfacings, log.surfacings[1:])
             if (k := reported_at(log, end)) is not None and log.current_t[k] <= start.time
             and end.t_first - begin.t_last <= PAST_DIVE_HOURS * 3600.0]
    return pairs[-PAST_DIVES:]


def flight_std(errors: list[np.ndarray]) -> float:
    """The flight's error through the water, m/s per component (F3a), of the velocity errors ``errors`` (m/s,
    north, east: the miss of each past dive's hindcast in its true current over its duration), pooled with
    FLIGHT_STD counted as FLIGHT_PRIOR_WEIGHT dives."""
    squares = sum(float(u @ u) / 2.0 for u in errors)
    return math.sqrt((squares + FLIGHT_PRIOR_WEIGHT * FLIGHT_STD ** 2) / (len(errors) + FLIGHT_PRIOR_WEIGHT))


# ------------------------------------------------------------------ the region (F4)

def region(points: np.ndarray, sigma: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """The 95 % region of surfacing positions (m, north, east): the ellipse of the members' mean and covariance
    (F4), or with one member (``sigma``: std m per axis, stated) the ellipse of that spread about it; its
    outline (ELLIPSE_POINTS, 2) m and its area m^2."""
    centre = points.mean(axis=0)
    cov = np.cov(points.T) if len(points) > 2 else np.diag(np.asarray(sigma, dtype=float) ** 2)
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, 1.0)                    # at least 1 m: a fix's own scatter
    a = np.linspace(0.0, 2.0 * math.pi, ELLIPSE_POINTS, endpoint=False)
    outline = centre + (np.column_stack([np.cos(a), np.sin(a)]) * np.sqrt(P95 * vals)) @ vecs.T
    return outline, float(math.pi * P95 * math.sqrt(vals[0] * vals[1]))


def inside(outline: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` lies inside the polygon ``outline`` (m), by the ray crossing rule."""
    x, y = outline[:, 0], outline[:, 1]
    x2, y2 = np.roll(x, -1), np.roll(y, -1)
    crosses = ((y > point[1]) != (y2 > point[1])) & \
        (point[0] < x + (point[1] - y) * (x2 - x) / np.where(y2 == y, 1e-300, y2 - y))
    return bool(crosses.sum() % 2)


# ------------------------------------------------------------------ positions

def to_geodetic(start: Start, ne: np.ndarray) -> np.ndarray:
    """(lat, lon) deg of (north, east) m of the start fix, rows."""
    lat, lon = geodetic_from_local(ne[..., 0], ne[..., 1], start.latitude, start.longitude)
    return np.stack([lat, lon], axis=-1)


def to_local(start: Start, lat, lon) -> np.ndarray:
    """(north, east) m of the start fix of (lat, lon) deg."""
    return np.stack(local_from_geodetic(lat, lon, start.latitude, start.longitude), axis=-1)


def iso(t: float) -> str:
    """ISO 8601 UTC of a UNIX time."""
    return datetime.fromtimestamp(float(t), timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def parse_time(text: str, name: str = "--start") -> float:
    """UNIX s of an ISO 8601 time (UTC unless it says its zone); ConfigError naming ``name``."""
    try:
        t = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise ConfigError(name, "must be an ISO 8601 time, e.g. 2019-08-09T15:27:00Z", text) from None
    return (t if t.tzinfo else t.replace(tzinfo=timezone.utc)).timestamp()


def mission_path(path: str | Path) -> Path:
    """A mission file that exists; ConfigError naming --mission."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("--mission", f"{path} is not a file (a Slocum .mi)")
    return path
