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

import functools
import os
import re
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import dbdreader
import gsw
import numpy as np
from scipy.signal import find_peaks

from .errors import ConfigError
from .water import RHO_RANGE
from .frames import wrap

# the file names read_flight reads: engineering, science, and their compressed forms
SLOCUM_SUFFIXES = (".dbd", ".sbd", ".mbd", ".ebd", ".tbd", ".nbd", ".dcd", ".scd", ".mcd", ".ecd", ".tcd", ".ncd")
SURFACE_DEPTH = 1.0          # m; shallower is at the surface
GAP = 120.0                  # s; a longer pause of the flight computer's cycle is a gap (between missions, files):
                             # no leg spans it and no replay carries its state across it
PRESSURE_AGE = 60.0          # s; a cycle without an m_pressure sample this near is no flight record (dropped)
LEG_MIN_EXCURSION = 10.0     # m; a dive or climb reaches below the 10 m surface layer, changing depth this much
PUMP_RATE = 0.5e-6           # m^3/s (0.5 cc/s): the buoyancy drive moving; the sensor's 4 s noise is ~0.1 cc/s
PUMP_MIN_VOLUME = 10e-6      # m^3 (10 cc): a pump run moves at least this much (a single noisy jump ~2.5 cc)
BUOYANCY_SENSORS = ("m_de_oil_vol", "m_ballast_pumped")     # oil-bladder (deep) and seawater-pump Slocums
CTD_SENSORS = {"science": ("sci_water_cond", "sci_water_temp", "sci_water_pressure"),
               "engineering": ("m_water_cond", "m_water_temp", "m_water_pressure")}
MAX_VERTICAL_SPEED = 1.0     # m/s; faster is no glider (they fly at 0.1-0.5 m/s): a corrupt record
RHO_G = 1.0e4                # Pa/m, seawater's hydrostatic gradient (1 dbar per m) for that bound
_HEADER_MIN_BYTES = 128      # shorter than the ASCII header: truncated (dbdreader 0.6.3 would loop forever on it)
_HEADER_MAX_LINES = 64       # lines of a Slocum file's ASCII header, at most (a real one has 14-16)
_HEADER_LINE_BYTES = 256     # bytes of one header line, at most
_MAX_SENSORS = 20000         # sensors of a Slocum sensor list, at most (1385 in the shipped log)
# what each sensor read can hold, in Slocum units: a sample outside is a corrupt record, no measurement
SENSOR_RANGES = {"m_present_time": (3.15e8, 2.0 ** 32),                 # s, UNIX time: 1980 to 2106
                 "m_pressure": (-1.0, 1200.0), "sci_water_pressure": (-1.0, 1200.0),
                 "m_water_pressure": (-1.0, 1200.0),                    # bar, gauge: the deepest ocean is 1100
                 "m_pitch": (-np.pi, np.pi), "m_roll": (-np.pi, np.pi), "m_heading": (-4 * np.pi, 4 * np.pi),
                 "m_fin": (-np.pi / 2, np.pi / 2),                      # rad
                 "m_battpos": (-50.0, 50.0),                            # in
                 "m_de_oil_vol": (-5000.0, 5000.0), "m_ballast_pumped": (-5000.0, 5000.0),     # cc
                 "m_gps_lat": (-9000.0, 9000.0), "m_gps_lon": (-18000.0, 18000.0),             # DDMM.mmm
                 "m_water_vx": (-10.0, 10.0), "m_water_vy": (-10.0, 10.0),                     # m/s
                 "m_battery": (0.0, 100.0),                                                    # V
                 "m_depth": (-5.0, 12000.0), "m_water_depth": (0.0, 12000.0),                 # m (-1: no echo)
                 "c_wpt_lat": (-9000.0, 9000.0), "c_wpt_lon": (-18000.0, 18000.0),             # DDMM.mmm
                 "sci_water_cond": (0.0, 10.0), "m_water_cond": (0.0, 10.0),                   # S/m
                 "sci_water_temp": (-5.0, 50.0), "m_water_temp": (-5.0, 50.0)}                 # deg C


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
    battery_t: np.ndarray        # s, samples of the battery's voltage (m_battery; none if not logged)
    battery_voltage: np.ndarray  # V
    glider: str | None           # the glider's name (the files' full_filename before -YYYY-DDD-M-S)
    file_spans: tuple[tuple[str, float, float], ...]   # (file stem, first and last cycle, s) of each
                                 # engineering file with cycles in the record, in time order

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


@dataclass(frozen=True)
class Surfacing:
    """One surfacing of a glider's logs (UNIX s, deg): its climb to the surface began at ``t_begin``; its GPS
    fixes run from the first (``t_first``, ``lat_first``, ``lon_first``) to the last before the next dive."""
    t_begin: float
    t_first: float
    lat_first: float
    lon_first: float
    t_last: float
    lat_last: float
    lon_last: float


@dataclass(frozen=True)
class SurfaceLog:
    """What a glider's logs say about where it surfaced and what it knew (``read_surfacings``): UNIX s, m, deg,
    m/s; NED (north, east) currents."""
    files: tuple[str, ...]
    glider: str | None
    t: np.ndarray                  # s, the depth record (m_depth, else m_pressure)
    depth: np.ndarray              # m
    fix_t: np.ndarray              # s, every GPS fix
    fix_lat: np.ndarray            # deg
    fix_lon: np.ndarray            # deg
    surfacings: tuple[Surfacing, ...]
    current_t: np.ndarray          # s, the glider's own depth-averaged current (m_water_vx/vy) updates
    current_ned: np.ndarray        # (n, 2) m/s, (north, east)
    waypoint_t: np.ndarray         # s, the waypoint steered to (c_wpt_lat/lon; none if not logged)
    waypoint_lat: np.ndarray       # deg
    waypoint_lon: np.ndarray       # deg
    water_depth_t: np.ndarray      # s, the altimeter's water depth (m_water_depth; none if not logged)
    water_depth: np.ndarray        # m
    ctd: CTDSamples | None         # t in UNIX s; None if the logs have no CTD


# ------------------------------------------------------------------ reading

def shipped_log() -> Path:
    """The deep Slocum log dbdreader ships (ammonite, 2008, one yo to 603 m; docs/real_flights.md)."""
    return Path(dbdreader.__file__).resolve().parent / "data" / "ammonite-2008-028-01-000.mbd"


def _cache_folder(cache_dir) -> Path | None:
    """The folder the factored logs' cache files are read from (never written: read_flight)."""
    if cache_dir is None:
        default = dbdreader.DBDCache.CACHEDIR
        return Path(default) if default and os.path.isdir(default) else None
    if not str(cache_dir):
        raise ConfigError("cache_dir", "must name a folder, got ''")
    if not Path(cache_dir).is_dir():
        raise ConfigError("cache_dir", f"{cache_dir} is not a folder")
    try:
        os.listdir(cache_dir)
    except OSError as e:
        raise ConfigError("cache_dir", f"{cache_dir} cannot be read: {e.strerror or e}") from None
    return Path(cache_dir)


def _dbdreader(path: str, call, *args, **kwargs):
    """The one place the project calls dbdreader: ``call(*args, **kwargs)``, with whatever dbdreader raises
    on a bad file (its DbdError, a SystemError of its C reader, the IndexError or ValueError of a corrupt
    sensor list, ...) a one-line ConfigError naming the file."""
    try:
        return call(*args, **kwargs)
    except dbdreader.DbdError as e:
        reasons = {dbdreader.DBD_ERROR_INVALID_DBD_FILE: "not a Slocum log (no dbd_label header)",
                   dbdreader.DBD_ERROR_INVALID_ENCODING: "a Slocum log of an encoding dbdreader does not read",
                   dbdreader.DBD_ERROR_DECOMPRESSION_ERROR: "a compressed Slocum log that does not decompress"}
        raise ConfigError(path, reasons.get(e.value, f"unreadable Slocum log ({_first_line(e)})")) from None
    except Exception as e:                  # noqa: BLE001 -- a corrupt file makes dbdreader fail in any way
        raise ConfigError(path, f"corrupt Slocum log ({type(e).__name__}: {_first_line(e)})") from None


def _first_line(e: Exception) -> str:
    lines = [line.strip() for line in str(e).splitlines() if line.strip()]
    return lines[0] if lines else type(e).__name__


def _header_lines(path: str, count: int = _HEADER_MAX_LINES) -> list[bytes]:
    """The first ``count`` lines of a file (decompressed by dbdreader if it is compressed)."""
    opener = dbdreader.decompress.CompressedFile if dbdreader.decompress.is_compressed(path) else \
        functools.partial(open, mode="rb")
    with opener(path) as fp:
        return [fp.readline(_HEADER_LINE_BYTES) for _ in range(count)]


def check_sensor_list(lines: list[bytes], header: dict[str, str], where: str) -> None:
    """The sensor list of a full header, or of a factored one's cache file, against the file's header:
    ``total_num_sensors`` lines ``s: T|F INDEX CYCLE_INDEX BYTES NAME UNIT``, numbered in order, of which
    ``sensors_per_cycle`` are in the cycle (CYCLE_INDEX 0, 1, ...). ``where`` names the list in the message."""
    total, per_cycle = int(header["total_num_sensors"]), int(header["sensors_per_cycle"])
    if len(lines) < total or not all(line.endswith(b"\n") for line in lines[:total]):
        n = sum(1 for line in lines[:total] if line.endswith(b"\n"))
        raise ConfigError(where, f"truncated Slocum log header (the sensor list ends after {n} of its "
                          f"{total} sensors)")
    in_cycle = []
    for i, line in enumerate(lines[:total]):
        words = line.decode("ascii", "replace").split()
        if not (len(words) == 7 and words[0] == "s:" and words[1] in "TF" and words[2] == str(i)
                and re.fullmatch(r"-1|\d+", words[3]) and words[4] in ("1", "2", "4", "8")):
            raise ConfigError(where, f"corrupt Slocum sensor list (sensor {i}: {line[:80]!r})")
        if words[3] != "-1":
            in_cycle.append(int(words[3]))
    if sorted(in_cycle) != list(range(per_cycle)):
        raise ConfigError(where, f"corrupt Slocum sensor list ({len(in_cycle)} sensors in the cycle, not the "
                          f"{per_cycle} of the log's header, numbered 0 to {per_cycle - 1})")


def _header(path: str) -> dict[str, str]:
    """The ASCII header of one file (``key: value`` lines, num_ascii_tags of them), read before dbdreader
    sees the file: dbdreader loops forever on a header whose count of lines is wrong or missing."""
    lines = _dbdreader(path, _header_lines, path)
    text = [line.decode("ascii", "replace").rstrip("\r\n") for line in lines]
    if not text[0].startswith("dbd_label:"):
        raise ConfigError(path, "not a Slocum log (no dbd_label header)")
    fields = [tuple(part.strip() for part in line.split(":", 1)) for line in text]
    at = [i for i, f in enumerate(fields) if f[0] == "num_ascii_tags" and len(f) == 2]
    if not at:
        raise ConfigError(path, "corrupt Slocum log header (no num_ascii_tags line)")
    tags = fields[at[0]][1]
    if not tags.isdigit() or not at[0] < int(tags) <= _HEADER_MAX_LINES:
        raise ConfigError(path, f"corrupt Slocum log header (num_ascii_tags {tags!r} on line {at[0] + 1})")
    if not all(line.endswith(b"\n") for line in lines[:int(tags)]):
        raise ConfigError(path, f"truncated Slocum log header (fewer than its {tags} lines)")
    header = dict(reversed([f for f in fields[:int(tags)] if len(f) == 2]))       # the first of a key given twice
    for key in ("total_num_sensors", "sensors_per_cycle", "state_bytes_per_cycle", "sensor_list_factored"):
        if not header.get(key, "").isdigit():
            raise ConfigError(path, f"corrupt Slocum log header ({key} {header.get(key)!r}, not a count)")
    total, per_cycle, state = (int(header[k]) for k in ("total_num_sensors", "sensors_per_cycle",
                                                        "state_bytes_per_cycle"))
    if not 0 < per_cycle <= total or state != -(-per_cycle // 4) or header["sensor_list_factored"] not in "01":
        raise ConfigError(path, f"corrupt Slocum log header (sensors_per_cycle {per_cycle}, total_num_sensors "
                          f"{total}, state_bytes_per_cycle {state}, sensor_list_factored "
                          f"{header['sensor_list_factored']}: not a consistent set)")
    if not re.fullmatch(r"[0-9A-Fa-f]{1,16}", header.get("sensor_list_crc", "")) or total > _MAX_SENSORS:
        raise ConfigError(path, f"corrupt Slocum log header (sensor_list_crc {header.get('sensor_list_crc')!r}, "
                          f"total_num_sensors {total})")
    if header["sensor_list_factored"] == "0":
        check_sensor_list(_dbdreader(path, _header_lines, path, int(tags) + total)[int(tags):], header, path)
    return header


class _File:
    """One Slocum file opened by dbdreader, its sensor list checked against its header. Its cache file
    comes from the project's ``private`` folder of this read: a factored header's copied there from the
    user's ``cache`` folder, a full header's written there by dbdreader (never into the user's folder, so
    that a corrupt log cannot change how a later one is read)."""

    def __init__(self, path: str):
        if not os.path.isfile(path):
            raise ConfigError(path, "no such file")
        if os.path.getsize(path) < _HEADER_MIN_BYTES:
            raise ConfigError(path, f"not a Slocum log: {os.path.getsize(path)} bytes, shorter than a log's header")
        self.path = path
        self.header = _header(path)
        self.factored = self.header["sensor_list_factored"] == "1"
        self.science = dbdreader.MultiDBD.isScienceDataFile(path)
        self.dbd = None
        name = self.header.get("full_filename", "")
        self.glider = m.group(1) if (m := re.fullmatch(r"(.+)-\d{4}-\d+-\d+-\d+", name)) else None
        self.stem = os.path.splitext(os.path.basename(path))[0]

    def open(self, cache: Path | None, private: str) -> None:
        path, header = self.path, self.header
        cache_id = header["sensor_list_crc"].lower()
        if self.factored:
            source = self._copy_cache(cache_id, cache, private)
            if source is None:
                raise ConfigError(path, f"needs the cache file {cache_id}.cac, not in {cache or 'dbdreader’s folder'} "
                                        f"(cache_dir / --cache-dir sets the folder)")
            copied = os.path.join(private, cache_id + ".cac")
            if os.path.exists(copied):          # (a .ccc is decompressed by dbdreader, and checked by it)
                with open(copied, "rb") as fp:
                    lines = [fp.readline(_HEADER_LINE_BYTES) for _ in range(int(header["total_num_sensors"]))]
                check_sensor_list(lines, header, f"{path} (cache file {source})")
        self.dbd = _dbdreader(path, dbdreader.DBD, path, cacheDir=private)

    @staticmethod
    def _copy_cache(cache_id: str, cache: Path | None, private: str) -> Path | None:
        """The user's cache file (or its compressed .ccc form) of ``cache_id`` copied into ``private`` (None if
        it has none); the file in ``private`` if a log of this read already put it there."""
        if os.path.exists(os.path.join(private, cache_id + ".cac")):
            return Path(private) / (cache_id + ".cac")
        for suffix in (".cac", ".ccc"):
            if cache is not None and (cache / (cache_id + suffix)).is_file():
                shutil.copyfile(cache / (cache_id + suffix), os.path.join(private, cache_id + suffix))
                return cache / (cache_id + suffix)
        return None

    def get(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        t, v = _dbdreader(self.path, self.dbd.get, name, decimalLatLon=False)
        return np.asarray(t, dtype=float), np.asarray(v, dtype=float)


class _Log:
    """The files merged on time: each sensor's (epoch s, Slocum units) samples over all files, the science
    files' where they have the sensor, less those not finite or outside SENSOR_RANGES; samples repeated exactly (the same file twice, a .mbd and the .sbd
    of the same data) merged into one; less the flight-computer cycles found corrupt (``bad``, epoch s)."""

    def __init__(self, paths: list[str], cache: Path | None, private: str):
        self.files = ", ".join(os.path.basename(p) for p in paths)
        self.opened = [_File(path) for path in paths]
        gliders = {f.glider: f.path for f in self.opened if f.glider is not None}
        if len(gliders) > 1:
            raise ConfigError("log", "files of more than one glider (" + ", ".join(
                f"{g}: {os.path.basename(p)}" for g, p in gliders.items()) + "): give the files of one glider")
        self.glider = next(iter(gliders), None)
        self.bad = np.array([])
        self._samples: dict[str, tuple] = {}
        # full headers first: a factored file of the same id then reads the list a log of this read carries
        for f in sorted(self.opened, key=lambda f: f.factored):
            f.open(cache, private)

    def close(self) -> None:
        for f in self.opened:
            if f.dbd is not None:
                f.dbd.close()

    def file_spans(self, t_epoch: np.ndarray) -> list[tuple[str, float, float]]:
        """(stem, first, last epoch s) of the cycles ``t_epoch`` each engineering file holds, in time order."""
        spans = {}
        for f in self.opened:
            if not f.science and "m_present_time" in f.dbd.parameterNames:
                mine = t_epoch[np.isin(t_epoch, f.get("m_present_time")[0])]
                if mine.size:
                    a, b = spans.get(f.stem, (mine[0], mine[-1]))
                    spans[f.stem] = (min(a, mine[0]), max(b, mine[-1]))
        return sorted(((stem, float(a), float(b)) for stem, (a, b) in spans.items()), key=lambda s: s[1])

    def has(self, name: str) -> bool:
        return len(self.series(name)[0]) > 0

    def _merged(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, v, first): the sensor's samples of all files in time order, exact repeats merged; ``first``
        marks each file's first record."""
        if name in self._samples:
            return self._samples[name]
        files = [f for f in self.opened if name in f.dbd.parameterNames]
        if any(f.science for f in files):
            files = [f for f in files if f.science]
        parts = [f.get(name) for f in files]
        t = np.concatenate([np.zeros(0)] + [p[0] for p in parts])
        v = np.concatenate([np.zeros(0)] + [p[1] for p in parts])
        first = np.concatenate([np.zeros(0, dtype=bool)] + [np.arange(len(p[0])) == 0 for p in parts])
        lo, hi = SENSOR_RANGES.get(name, (-np.inf, np.inf))
        finite = np.isfinite(t) & np.isfinite(v) & (v >= lo) & (v <= hi)     # else no measurement: a corrupt record
        order = np.flatnonzero(finite)[np.argsort(t[finite], kind="stable")]
        t, v, first = t[order], v[order], first[order]
        repeat = np.zeros(t.size, dtype=bool)
        repeat[1:] = (t[1:] == t[:-1]) & (v[1:] == v[:-1])
        self._samples[name] = t[~repeat], v[~repeat], first[~repeat]
        return self._samples[name]

    def series(self, name: str, needed_for: str | None = None, with_first: bool = False):
        """(t, v) of one sensor over all files (and which samples are a file's first record); empty (or a
        ConfigError naming the sensor when it is ``needed_for`` something) if the files have no data."""
        t, v, first = self._merged(name)
        keep = ~np.isin(t, self.bad)
        t, v, first = t[keep], v[keep], first[keep]
        if needed_for is not None and len(t) == 0:
            raise ConfigError(name, f"no data in {self.files} (needed for the {needed_for})")
        return (t, v, first) if with_first else (t, v)

    def on(self, t_epoch: np.ndarray, name: str, needed_for: str | None = None) -> np.ndarray:
        """One sensor interpolated linearly in time onto ``t_epoch``."""
        return np.interp(t_epoch, *self.series(name, needed_for or name))


def sample_age(t: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """The time (s) from each of ``t`` to the nearest of ``samples`` (sorted, at least one)."""
    i = np.searchsorted(samples, t)
    before = samples[np.clip(i - 1, 0, len(samples) - 1)]
    after = samples[np.clip(i, 0, len(samples) - 1)]
    return np.minimum(np.abs(t - before), np.abs(after - t))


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
    tc, cond, first_of_file = log.series(names[0], "CTD conductivity", with_first=True)
    temp = log.on(tc, names[1], "CTD temperature")
    p = bar_to_pa(log.on(tc, names[2], "CTD pressure"))
    keep = ~first_of_file & (cond > 0)
    tc, cond, temp, p = tc[keep], cond[keep], temp[keep], p[keep]
    lat, lon = np.interp(tc, gps_t, gps_lat), np.interp(tc, gps_t, gps_lon)
    p_dbar = pa_to_dbar(p)
    with np.errstate(all="ignore"):             # a corrupt record's density is not finite: dropped below
        sa = gsw.SA_from_SP(gsw.SP_from_C(siemens_per_m_to_ms_per_cm(cond), temp, p_dbar), p_dbar, lon, lat)
        rho = gsw.rho(sa, gsw.CT_from_t(sa, temp, p_dbar), p_dbar)
    water = (rho >= RHO_RANGE[0]) & (rho <= RHO_RANGE[1])        # else no sea water: a corrupt record
    if water.sum() < 2:
        raise ConfigError(names[0], f"fewer than 2 CTD records of sea water in {log.files} (needed for the "
                          f"in-situ density, {RHO_RANGE[0]:g}-{RHO_RANGE[1]:g} kg/m^3)")
    return CTDSamples(tc[water] - epoch0, p[water], temp[water], cond[water], sa[water], rho[water])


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


def split_at_gaps(t: np.ndarray, spans) -> list[tuple[int, int]]:
    """Sample spans (first, last + 1) cut where the time base pauses longer than GAP (s)."""
    cuts = np.flatnonzero(np.diff(t) > GAP) + 1
    out = []
    for start, stop in spans:
        inside = cuts[(cuts > start) & (cuts < stop)]
        out += [(int(a), int(b)) for a, b in zip(np.r_[start, inside], np.r_[inside, stop])]
    return out


def segment(t: np.ndarray, depth: np.ndarray) -> tuple[Leg, ...]:
    """Surface, dive and climb legs in time order, covering all samples. Submerged: deeper than
    SURFACE_DEPTH over a run reaching LEG_MIN_EXCURSION, cut at the gaps of the time base (GAP); inside a run
    the legs change at the depth's turning points of at least LEG_MIN_EXCURSION prominence (the inflections
    of the yos)."""
    n = len(t)
    under = np.r_[False, depth > SURFACE_DEPTH, False]
    edges = np.flatnonzero(np.diff(under.astype(int)))
    bounds, kinds = [0], []
    for start, stop in split_at_gaps(t, zip(edges[::2], edges[1::2])):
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
    with tempfile.TemporaryDirectory(prefix="glider_sim-cache-") as private:
        return _read(paths, cache, private)


def _read(paths: list[str], cache: Path | None, private: str) -> FlightRecord:
    log = _Log(paths, cache, private)
    try:
        t_epoch = log.series("m_present_time", "time base")[0]
        age = sample_age(t_epoch, log.series("m_pressure", "depth")[0])
        log.bad = t_epoch[corrupt_cycles(t_epoch, bar_to_pa(log.on(t_epoch, "m_pressure"))) | (age > PRESSURE_AGE)]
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
        spans = log.file_spans(t_epoch)
        battery_t, battery_voltage = log.series("m_battery")
    finally:
        log.close()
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
        current_t=cur_t - epoch0, current_ned=np.column_stack([vy, vx]), ctd=ctd, glider=log.glider,
        battery_t=battery_t - epoch0, battery_voltage=battery_voltage, file_spans=tuple((stem, a - epoch0, b - epoch0) for stem, a, b in spans))


FIX_GAP = 60.0               # s; fixes further apart belong to different visits to the surface
SURFACING_MIN = 60.0         # s of fixes, at least, of a surfacing (a climb that breaks the surface has seconds)


def surfacings(t: np.ndarray, depth: np.ndarray, fix_t: np.ndarray, fix_lat: np.ndarray,
               fix_lon: np.ndarray) -> tuple[Surfacing, ...]:
    """The surfacings of a depth record (``t`` s, ``depth`` m) and its GPS fixes: runs of fixes (gaps under
    FIX_GAP) that begin at the surface (shallower than SURFACE_DEPTH) and span SURFACING_MIN; runs with no
    dive of LEG_MIN_EXCURSION between them are one surfacing; ``t_begin``: the start of the climb to it (the
    depth's last turning point before it, from ``segment``)."""
    if len(fix_t) == 0:
        return ()
    cuts = np.flatnonzero(np.diff(fix_t) > FIX_GAP) + 1
    runs = [(a, b) for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(fix_t)])
            if fix_t[b - 1] - fix_t[a] >= SURFACING_MIN and np.interp(fix_t[a], t, depth) < SURFACE_DEPTH]
    merged: list[list[int]] = []
    for a, b in runs:
        between = (t > fix_t[merged[-1][1] - 1]) & (t < fix_t[a]) if merged else np.zeros(t.shape, dtype=bool)
        if merged and not (depth[between] >= LEG_MIN_EXCURSION).any():
            merged[-1][1] = b
        else:
            merged.append([a, b])
    climbs = [leg.t0 for leg in segment(t, depth) if leg.kind == "climb"]
    out = []
    for a, b in merged:
        before = [c for c in climbs if c < fix_t[a]]
        out.append(Surfacing(float(before[-1] if before else fix_t[a]), float(fix_t[a]), float(fix_lat[a]),
                             float(fix_lon[a]), float(fix_t[b - 1]), float(fix_lat[b - 1]), float(fix_lon[b - 1])))
    return tuple(out)


def read_surfacings(paths: Sequence[str | Path], cache_dir: str | Path | None = None) -> SurfaceLog:
    """Where and when the glider of one or several Slocum files surfaced, its depth-averaged currents, the
    waypoints it steered to, the water depth under it and its CTD (``SurfaceLog``): any files, also the
    subsets (.sbd/.tbd) a glider sends home, that hold a depth and GPS positions; ConfigError on bad input."""
    paths = [str(p) for p in paths]
    if not paths:
        raise ConfigError("log", "no Slocum file given")
    cache = _cache_folder(cache_dir)
    with tempfile.TemporaryDirectory(prefix="glider_sim-cache-") as private:
        log = _Log(paths, cache, private)
        try:
            if log.has("m_depth"):
                t, depth = log.series("m_depth")
            else:
                t, p = log.series("m_pressure", "depth (m_depth or m_pressure)")
                depth = None
            fix_t, lat = log.series("m_gps_lat", "GPS position")
            lat, lon = ddmm_to_degrees(lat), ddmm_to_degrees(log.on(fix_t, "m_gps_lon", "GPS position"))
            if depth is None:
                depth = -gsw.z_from_p(pa_to_dbar(bar_to_pa(p)), np.interp(t, fix_t, lat))
            cur_t, vx = log.series("m_water_vx")
            vy = log.on(cur_t, "m_water_vy") if len(cur_t) else cur_t
            wpt_t, wpt_lat = log.series("c_wpt_lat")
            wpt_lon = log.on(wpt_t, "c_wpt_lon") if len(wpt_t) else wpt_t
            wd_t, wd = log.series("m_water_depth")
            has_ctd = any(log.has(names[0]) for names in CTD_SENSORS.values())
            ctd = _ctd(log, fix_t, lat, lon, 0.0) if has_ctd else None
        finally:
            log.close()
    return SurfaceLog(tuple(paths), log.glider, t, depth, fix_t, lat, lon, surfacings(t, depth, fix_t, lat, lon), cur_t,
                      np.column_stack([vy, vx]), wpt_t, ddmm_to_degrees(wpt_lat), ddmm_to_degrees(wpt_lon),
                      wd_t, wd, ctd)


def read_sensors(paths: Sequence[str | Path], cache_dir: str | Path | None, names: Sequence[str]) -> tuple:
    """(t, *values): the UNIX times of the first of ``names``'s samples and every sensor of ``names`` on them
    (linear in time, a heading unwrapped first), in Slocum's units; all empty if one has no data."""
    with tempfile.TemporaryDirectory(prefix="glider_sim-cache-") as private:
        log = _Log([str(p) for p in paths], _cache_folder(cache_dir), private)
        try:
            series = [log.series(name) for name in names]
        finally:
            log.close()
    if any(len(t) == 0 for t, _ in series):
        return tuple(np.zeros(0) for _ in range(len(names) + 1))
    t = series[0][0]
    return (t, *(np.interp(t, ts, np.unwrap(v) if name == "m_heading" else v)
                 for name, (ts, v) in zip(names, series)))
