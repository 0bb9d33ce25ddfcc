"""Slocum glider logs to a flight record on the flight computer's time base (NED/FRD, SI units).

``read_flight(paths, cache_dir=None)`` reads one or several Slocum binary logs with dbdreader:
engineering ``.dbd/.sbd/.mbd`` and science ``.ebd/.tbd/.nbd`` files and their compressed forms
(``.dcd/.scd/.mcd/.ecd/.tcd/.ncd``), merged on time. Files with a factored header keep their sensor
list in the mission's cache files (``<cache id>.cac``): ``cache_dir`` is the folder that holds them
(default: dbdreader's, ``~/.local/share/dbdreader``); reading a file with a full header stores its
list there too, as dbdreader does. Every bad input is one line, a ``ConfigError`` naming the file
or sensor and the problem: a missing file, a file that is not a Slocum log, a missing cache file
(its id and the folder searched), a needed sensor without data, a log with no dive or climb.

The record's time base is the flight computer's cycle (``m_present_time``, every ~4 s); every
other sensor is interpolated onto it linearly in time (heading unwrapped first). Cycles that are no
measurement (a repeated time, an impossible pressure jump: the partial last cycle of a truncated
file) are dropped. Slocum's units
are converted once, here, by the named functions below (``inches_to_m``, ``cc_to_m3``,
``bar_to_pa``, ``ddmm_to_degrees``, ``siemens_per_m_to_ms_per_cm``). Sign conventions (Slocum
masterdata, checked against MODEL.md section 1):

- ``m_pitch`` > 0 nose up, ``m_roll`` > 0 starboard wing down, ``m_heading`` clockwise from north:
  these are the ZYX Euler angles theta, phi, psi of the body (FRD) in NED, unchanged (heading
  wrapped to [-pi, pi));
- ``m_battpos`` > 0 forward (nose down): the direction of ``r_px`` (the zero is the vehicle's);
- ``m_de_oil_vol`` / ``m_ballast_pumped`` > 0 buoyant (oil out to the bladder, water out);
- ``m_fin`` > 0 turns the glider to starboard (a positive yaw rate r in FRD);
- ``m_water_vx`` east, ``m_water_vy`` north: stored as NED (north, east).

In-situ density is TEOS-10 (gsw) from the CTD's conductivity, temperature and pressure at the GPS
position; each file's first CTD record is dropped (the value in memory when the file opened, not a
measurement: 10 deg C, 3 S/m in the shipped ammonite log).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import dbdreader
import gsw
import numpy as np
from scipy.signal import find_peaks

from .errors import ConfigError
from .frames import wrap

SURFACE_DEPTH = 1.0          # m; shallower is at the surface
LEG_MIN_EXCURSION = 10.0     # m; a dive or climb reaches below the 10 m surface layer, changing depth this much
PUMP_RATE = 0.5e-6           # m^3/s (0.5 cc/s): the buoyancy drive moving; the sensor's 4 s noise is ~0.1 cc/s
PUMP_MIN_VOLUME = 10e-6      # m^3 (10 cc): a pump run moves at least this much (a single noisy jump ~2.5 cc)
BUOYANCY_SENSORS = ("m_de_oil_vol", "m_ballast_pumped")     # oil-bladder (deep) and seawater-pump Slocums
CTD_SENSORS = {"science": ("sci_water_cond", "sci_water_temp", "sci_water_pressure"),
               "engineering": ("m_water_cond", "m_water_temp", "m_water_pressure")}
MAX_VERTICAL_SPEED = 1.0     # m/s; faster is no glider (they fly at 0.1-0.5 m/s): a corrupt record
RHO_G = 1.0e4                # Pa/m, seawater's hydrostatic gradient (1 dbar per m) for that bound
_HEADER_MIN_BYTES = 128      # shorter than the ASCII header: truncated (dbdreader 0.6.3 would loop forever on it)


# ------------------------------------------------------------------ Slocum units -> SI, at the edge

def inches_to_m(x):
    """Slocum lengths (in; ``m_battpos``) in m."""
    return np.asarray(x, dtype=float) * 0.0254


def cc_to_m3(x):
    """Slocum volumes (cc; ``m_de_oil_vol``, ``m_ballast_pumped``) in m^3."""
    return np.asarray(x, dtype=float) * 1e-6


def bar_to_pa(x):
    """Slocum pressures (bar, gauge; ``m_pressure``, ``*_water_pressure``) in Pa, gauge."""
    return np.asarray(x, dtype=float) * 1e5


def ddmm_to_degrees(x):
    """Slocum positions (NMEA ``[-]DDMM.mmm``: degrees x 100 + minutes) in decimal degrees."""
    x = np.asarray(x, dtype=float)
    degrees, minutes = np.divmod(np.abs(x), 100.0)
    return np.sign(x) * (degrees + minutes / 60.0)


def siemens_per_m_to_ms_per_cm(x):
    """Slocum conductivity (S/m) in mS/cm, the unit of TEOS-10's ``SP_from_C``."""
    return np.asarray(x, dtype=float) * 10.0


def pa_to_dbar(x):
    """Sea pressure in Pa to dbar, TEOS-10's pressure unit."""
    return np.asarray(x, dtype=float) * 1e-4


# ------------------------------------------------------------------ the record

@dataclass(frozen=True)
class Leg:
    """One leg of the flight: record samples ``start:stop``, from ``t0`` to ``t1`` (s, record time)."""
    kind: str            # "dive", "climb" or "surface"
    start: int
    stop: int
    t0: float
    t1: float


@dataclass(frozen=True)
class CTDSamples:
    """The CTD on its own time base (s, record time): the water column the glider flew through."""
    t: np.ndarray
    pressure: np.ndarray         # Pa, gauge (sea pressure)
    temperature: np.ndarray      # deg C, in situ
    conductivity: np.ndarray     # S/m
    salinity: np.ndarray         # absolute salinity SA, g/kg (TEOS-10)
    density: np.ndarray          # in-situ density, kg/m^3 (TEOS-10)


@dataclass(frozen=True)
class FlightRecord:
    """A Slocum flight on the flight computer's time base; SI units, NED/FRD (module docstring)."""
    files: tuple[str, ...]
    epoch0: float                # UNIX time (s, UTC) of t = 0, the first flight-computer cycle
    t: np.ndarray                # s
    pressure: np.ndarray         # Pa, gauge (m_pressure)
    depth: np.ndarray            # m, TEOS-10 depth of the pressure at the GPS latitude
    density: np.ndarray          # kg/m^3, in situ (CTD, interpolated in time)
    temperature: np.ndarray      # deg C, in situ
    salinity: np.ndarray         # g/kg, absolute
    pitch: np.ndarray            # rad, theta (> 0 nose up)
    roll: np.ndarray             # rad, phi (> 0 starboard wing down)
    heading: np.ndarray          # rad, psi (clockwise from north), in [-pi, pi)
    battery_position: np.ndarray  # m, > 0 forward
    buoyancy_drive: np.ndarray   # m^3, > 0 buoyant
    buoyancy_sensor: str         # "m_de_oil_vol" (oil bladder) or "m_ballast_pumped" (seawater pump)
    rudder: np.ndarray           # rad, > 0 turns to starboard
    pump_active: np.ndarray      # bool: the buoyancy drive is moving
    pump_intervals: tuple[tuple[float, float], ...]   # s, (start, end) of each pump run
    legs: tuple[Leg, ...]        # surface, dive and climb legs in time order, covering the record
    gps_t: np.ndarray            # s, GPS fixes
    gps_lat: np.ndarray          # deg
    gps_lon: np.ndarray          # deg
    current_t: np.ndarray        # s, updates of the glider's own depth-averaged current
    current_ned: np.ndarray      # (n, 2) m/s, (north, east) (m_water_vy, m_water_vx)
    ctd: CTDSamples

    @property
    def epoch(self) -> np.ndarray:
        """UNIX time (s, UTC) of each sample."""
        return self.epoch0 + self.t

    def leg_mask(self, kind: str) -> np.ndarray:
        """Samples on the legs of one kind ("dive", "climb", "surface")."""
        mask = np.zeros(self.t.shape, dtype=bool)
        for leg in self.legs:
            if leg.kind == kind:
                mask[leg.start:leg.stop] = True
        return mask


# ------------------------------------------------------------------ reading

def shipped_log() -> Path:
    """The deep Slocum log dbdreader ships (ammonite, 2008, one yo to 603 m; REAL_FLIGHTS.md)."""
    return Path(dbdreader.__file__).resolve().parent / "data" / "ammonite-2008-028-01-000.mbd"


def _cache_folder(cache_dir) -> str:
    if cache_dir is None:
        return dbdreader.DBDCache.CACHEDIR
    if not Path(cache_dir).is_dir():
        raise ConfigError("cache_dir", f"{cache_dir} is not a folder")
    return str(cache_dir)


def _open_header(path: str, cache: str) -> None:
    """Read one file's header with dbdreader (which stores a full header's sensor list in the cache
    folder); a failed read leaves no new cache file behind (a truncated one would break later reads)."""
    cached = set(os.listdir(cache))
    try:
        dbdreader.DBD(path, cacheDir=cache).close()
    except Exception:
        for name in set(os.listdir(cache)) - cached:    # a cache file dbdreader began from a bad header
            os.remove(os.path.join(cache, name))
        raise


def _check_file(path: str, cache: str) -> None:
    """Open one file's header with dbdreader; every problem as a one-line ConfigError naming the file."""
    if not os.path.isfile(path):
        raise ConfigError(path, "no such file")
    if os.path.getsize(path) < _HEADER_MIN_BYTES:
        raise ConfigError(path, f"not a Slocum log: {os.path.getsize(path)} bytes, shorter than a log's header")
    try:
        _open_header(path, cache)
    except dbdreader.DbdError as e:
        if e.value == dbdreader.DBD_ERROR_CACHE_NOT_FOUND:
            cache_id = next(iter(e.data.missing_cache_files))
            raise ConfigError(path, f"needs the cache file {cache_id}.cac, not in {cache} "
                                    f"(cache_dir / --cache-dir sets the folder)") from None
        reasons = {dbdreader.DBD_ERROR_INVALID_DBD_FILE: "not a Slocum log (no dbd_label header)",
                   dbdreader.DBD_ERROR_INVALID_ENCODING: "a Slocum log of an encoding dbdreader does not read",
                   dbdreader.DBD_ERROR_DECOMPRESSION_ERROR: "a compressed Slocum log that does not decompress"}
        raise ConfigError(path, reasons.get(e.value, f"unreadable Slocum log ({str(e).splitlines()[0]})")) from None
    except (KeyError, IndexError, ValueError, UnicodeDecodeError) as e:     # a header cut short
        raise ConfigError(path, f"truncated Slocum log header ({type(e).__name__}: {e})") from None


class _Log:
    """The files through dbdreader's MultiDBD: each sensor's (epoch s, Slocum units) samples, less
    the flight-computer cycles found corrupt (``bad``, epoch s)."""

    def __init__(self, paths: list[str], cache: str):
        self.files = ", ".join(os.path.basename(p) for p in paths)
        self.dbd = dbdreader.MultiDBD(filenames=paths, cacheDir=cache)
        self.bad = np.array([])

    def has(self, name: str) -> bool:
        return self.dbd.has_parameter(name) and len(self.series(name)[0]) > 0

    def series(self, name: str, needed_for: str | None = None, with_source: bool = False):
        """(t, v) of one sensor over all files (and the file of each sample); empty (or a ConfigError
        naming the sensor when it is ``needed_for`` something) if the files have no data."""
        t, v, source = np.array([]), np.array([]), []
        if self.dbd.has_parameter(name):
            (t, v), source = self.dbd.get(name, decimalLatLon=False, include_source=True)
        keep = ~np.isin(t, self.bad)
        t, v, source = np.asarray(t, dtype=float)[keep], np.asarray(v, dtype=float)[keep], \
            [s for s, k in zip(source, keep) if k]
        if needed_for is not None and len(t) == 0:
            raise ConfigError(name, f"no data in {self.files} (needed for the {needed_for})")
        return (t, v, source) if with_source else (t, v)

    def on(self, t_epoch: np.ndarray, name: str, needed_for: str | None = None) -> np.ndarray:
        """One sensor interpolated linearly in time onto ``t_epoch``."""
        return np.interp(t_epoch, *self.series(name, needed_for or name))


def corrupt_cycles(t: np.ndarray, pressure: np.ndarray) -> np.ndarray:
    """Cycles (bool) that are no measurement: a time not after the cycles before it, a pressure (Pa)
    not finite or jumping faster than MAX_VERTICAL_SPEED from both neighbours (from its one neighbour
    at an end). The partial last cycle of a truncated file is such a cycle."""
    bad = ~(t > np.maximum.accumulate(np.r_[-np.inf, t[:-1]])) | ~np.isfinite(pressure)
    good = np.flatnonzero(~bad)
    jump = ~(np.abs(np.diff(pressure[good])) <= MAX_VERTICAL_SPEED * RHO_G * np.diff(t[good]))
    if len(jump):
        bad[good[np.r_[jump[:1], jump] & np.r_[jump, jump[-1:]]]] = True
    return bad


def _flight_sensors(log: _Log, t_epoch: np.ndarray):
    """m_pressure, m_pitch, m_roll, m_heading, m_battpos, m_fin on the time base ``t_epoch``, in SI (pressure Pa, angles rad, battery m); the
    heading interpolated unwrapped, then wrapped to [-pi, pi)."""
    th, h = log.series("m_heading", "heading")
    return (bar_to_pa(log.on(t_epoch, "m_pressure")), log.on(t_epoch, "m_pitch"), log.on(t_epoch, "m_roll"),
            wrap(np.interp(t_epoch, th, np.unwrap(h))), inches_to_m(log.on(t_epoch, "m_battpos")),
            log.on(t_epoch, "m_fin"))


def _buoyancy_sensor(log: _Log) -> str:
    """The buoyancy drive the log records: the one of BUOYANCY_SENSORS with the most samples."""
    counts = {name: len(log.series(name)[0]) for name in BUOYANCY_SENSORS}
    name = max(counts, key=counts.get)
    if counts[name] < 2:
        raise ConfigError(" / ".join(BUOYANCY_SENSORS), f"no data in {log.files} (needed for the buoyancy drive)")
    return name


def _ctd(log: _Log, gps_t, gps_lat, gps_lon, epoch0: float) -> CTDSamples:
    """CTD samples (science files' if they have them, else the engineering copies), each file's first
    record dropped, with TEOS-10 absolute salinity and in-situ density at the GPS position."""
    names = CTD_SENSORS["science" if log.has(CTD_SENSORS["science"][0]) else "engineering"]
    tc, cond, source = log.series(names[0], "CTD conductivity", with_source=True)
    first_of_file = np.r_[True, [a is not b for a, b in zip(source[1:], source[:-1])]]
    temp = log.on(tc, names[1], "CTD temperature")
    p = bar_to_pa(log.on(tc, names[2], "CTD pressure"))
    keep = ~first_of_file & (cond > 0)
    if keep.sum() < 2:
        raise ConfigError(names[0], f"fewer than 2 CTD records in {log.files} (needed for the in-situ density)")
    tc, cond, temp, p = tc[keep], cond[keep], temp[keep], p[keep]
    lat, lon = np.interp(tc, gps_t, gps_lat), np.interp(tc, gps_t, gps_lon)
    p_dbar = pa_to_dbar(p)
    sa = gsw.SA_from_SP(gsw.SP_from_C(siemens_per_m_to_ms_per_cm(cond), temp, p_dbar), p_dbar, lon, lat)
    rho = gsw.rho(sa, gsw.CT_from_t(sa, temp, p_dbar), p_dbar)
    return CTDSamples(tc - epoch0, p, temp, cond, sa, rho)


def pump_runs(t: np.ndarray, volume: np.ndarray) -> tuple[tuple[float, float], ...]:
    """(start, end) times of the buoyancy drive's runs: consecutive cycles over which the volume
    (m^3) changes faster than PUMP_RATE, each run moving at least PUMP_MIN_VOLUME."""
    moving = np.abs(np.diff(volume)) > PUMP_RATE * np.diff(t)
    runs = []
    for i in np.flatnonzero(moving):
        if runs and runs[-1][1] == i:
            runs[-1][1] = i + 1
        else:
            runs.append([i, i + 1])
    return tuple((float(t[a]), float(t[b])) for a, b in runs if abs(volume[b] - volume[a]) >= PUMP_MIN_VOLUME)


def segment(t: np.ndarray, depth: np.ndarray) -> tuple[Leg, ...]:
    """Surface, dive and climb legs in time order, covering all samples. Submerged: deeper than
    SURFACE_DEPTH over a run reaching LEG_MIN_EXCURSION; inside a run the legs change at the
    depth's turning points of at least LEG_MIN_EXCURSION prominence (the inflections of the yos)."""
    n = len(t)
    under = np.r_[False, depth > SURFACE_DEPTH, False]
    edges = np.flatnonzero(np.diff(under.astype(int)))
    bounds, kinds = [0], []
    for start, stop in zip(edges[::2], edges[1::2]):
        run = depth[start:stop]
        if run.max() < LEG_MIN_EXCURSION:
            continue
        turns = np.sort(np.r_[find_peaks(run, prominence=LEG_MIN_EXCURSION)[0],
                              find_peaks(-run, prominence=LEG_MIN_EXCURSION)[0]]) + start
        if start > bounds[-1]:               # the surface before (none when the record starts submerged)
            bounds.append(int(start))
            kinds.append("surface")
        for a, b in zip(np.r_[start, turns], np.r_[turns, stop]):
            kinds.append("dive" if depth[b - 1] > depth[a] else "climb")
            bounds.append(int(b))
    if bounds[-1] < n:
        bounds.append(n)
        kinds.append("surface")
    return tuple(Leg(kind, a, b, float(t[a]), float(t[min(b, n - 1)]))
                 for kind, a, b in zip(kinds, bounds[:-1], bounds[1:]))


def read_flight(paths: Sequence[str | Path], cache_dir: str | Path | None = None) -> FlightRecord:
    """The flight record of one or several Slocum files (module docstring); ConfigError on bad input."""
    paths = [str(p) for p in paths]
    if not paths:
        raise ConfigError("log", "no Slocum file given")
    cache = _cache_folder(cache_dir)
    for path in paths:
        _check_file(path, cache)
    log = _Log(paths, cache)
    try:
        t_epoch = log.series("m_present_time", "time base")[0]
        log.bad = t_epoch[corrupt_cycles(t_epoch, bar_to_pa(log.on(t_epoch, "m_pressure")))]
        t_epoch = t_epoch[~np.isin(t_epoch, log.bad)]
        epoch0 = float(t_epoch[0])
        t = t_epoch - epoch0
        pressure, pitch, roll, heading, battpos, fin = _flight_sensors(log, t_epoch)
        drive_name = _buoyancy_sensor(log)
        drive = cc_to_m3(log.on(t_epoch, drive_name))
        gps_te, gps_lat = log.series("m_gps_lat", "GPS position")
        gps_lat, gps_lon = ddmm_to_degrees(gps_lat), ddmm_to_degrees(log.on(gps_te, "m_gps_lon", "GPS position"))
        ctd = _ctd(log, gps_te, gps_lat, gps_lon, epoch0)
        cur_t, vx = log.series("m_water_vx")
        vy = log.on(cur_t, "m_water_vy") if len(cur_t) else cur_t
    finally:
        log.dbd.close()
    lat = np.interp(t_epoch, gps_te, gps_lat)
    depth = -gsw.z_from_p(pa_to_dbar(pressure), lat)
    legs = segment(t, depth)
    if not any(leg.kind != "surface" for leg in legs):
        raise ConfigError("log", f"no dive or climb deeper than {LEG_MIN_EXCURSION:g} m in {log.files} "
                                 f"(maximum depth {depth.max():.1f} m)")
    runs = pump_runs(t, drive)
    pump_active = np.zeros(t.shape, dtype=bool)
    for a, b in runs:
        pump_active |= (t >= a) & (t <= b)
    return FlightRecord(
        files=tuple(paths), epoch0=epoch0, t=t, pressure=pressure, depth=depth,
        density=np.interp(t, ctd.t, ctd.density), temperature=np.interp(t, ctd.t, ctd.temperature),
        salinity=np.interp(t, ctd.t, ctd.salinity), pitch=pitch, roll=roll, heading=heading,
        battery_position=battpos, buoyancy_drive=drive, buoyancy_sensor=drive_name, rudder=fin,
        pump_active=pump_active, pump_intervals=runs, legs=legs,
        gps_t=gps_te - epoch0, gps_lat=gps_lat, gps_lon=gps_lon,
        current_t=cur_t - epoch0, current_ned=np.column_stack([vy, vx]), ctd=ctd)
