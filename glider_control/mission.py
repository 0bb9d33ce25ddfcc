"""The dive/climb mission: its configuration and its state machine (no ROS, no physics).

    DIVE --(depth >= dive_depth - lead, or altitude <= dive_altitude + lead)--> CLIMB
    CLIMB --(depth <= climb_depth + lead)--> DIVE ...
    after ``cycles`` dive-climb cycles the last CLIMB ends at climb_depth in SURFACE;
    any state --(abort(reason))--> ABORT (latched).

With ``waypoints`` (or a ``surface_every`` timer) SURFACE is also a stop on the way: the glider surfaces
after each ``cycles`` cycles (0: not by count), every ``surface_every`` s since its last surfacing, at each
waypoint achieved with ``surface_at_waypoint``, and for good after the last waypoint (or, without
waypoints, after its ``cycles``); at the surface it waits ``gps_wait`` s from its first fix (``surfaced``),
then dives again. The controller steers to the waypoints (glider_control.navigation).

The leads are the depths the vehicle still travels after the set-point switch
before its vertical motion reverses (computed by the controller from the
model), so that the inflections fall on the commanded depths. The mission
also holds the heading reference: ``heading_deg``, changed by the entries of
``heading_schedule`` as their times pass (seconds since the mission started)
and by a run-time change of ``heading_deg``, whichever came last. Every
transition is logged (logger ``glider_control.mission``) and kept in
``transitions``. Depth in m (down positive), times in s, angles in the
config in degrees.
"""
from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from enum import Enum
from typing import Any, Mapping

from glider_sim.errors import ConfigError
from glider_sim.checks import as_float
from glider_sim.geodesy import local_from_geodetic

from .missionfile import mission_keys, read
from .navigation import CORRECTIONS

LOG = logging.getLogger(__name__)


class MissionState(str, Enum):
    DIVE = "DIVE"
    CLIMB = "CLIMB"
    SURFACE = "SURFACE"
    ABORT = "ABORT"


# set-points changeable at run time (the node's dynamic parameters)
RUNTIME_KEYS = ("glide_angle_deg", "speed", "heading_deg", "dive_depth", "climb_depth")
HOVER_BAND = 1.0          # m: a depth that stays within this of where it was is hovering (hover_for, samedepth_for)
STALL_SPEED = 0.05        # m/s: slower through the water is stalled (stall_for, abort_stalled_for)
MAX_RANGE = 2e7           # m: a waypoint no further than this from the origin (half the Earth's circumference)
# allowed ranges (inclusive) of the float fields
_RANGES = {"glide_angle_deg": (5.0, 60.0), "speed": (0.05, 1.5), "heading_deg": (-360.0, 360.0),
           "dive_depth": (1.0, 11000.0), "climb_depth": (0.0, 11000.0), "max_depth": (1.0, 11000.0),
           "sensor_timeout": (0.1, 600.0), "max_turn_rate_deg": (0.05, 10.0), "heading_time_constant": (1.0, 1000.0),
           "control_rate": (0.1, 100.0), "arrival_radius": (1.0, 1e5), "surface_every": (0.0, 1e7),
           "gps_wait": (0.0, 86400.0), "dive_altitude": (0.0, 1000.0), "climb_altitude": (0.0, 1000.0),
           "hover_for": (0.0, 1e7), "overtime": (0.0, 1e8), "samedepth_for": (0.0, 1e7), "stall_for": (0.0, 1e7),
           "abort_stalled_for": (0.0, 1e7), "surfaced_ago": (0.0, 1e7),
           "max_waypoint_distance": (0.0, MAX_RANGE), "fin_deg": (-90.0, 90.0), "roll_deg": (-90.0, 90.0),
           **{f"{leg}_pitch_value": (-1e3, 1e3) for leg in ("dive", "climb", "surface")},
           **{f"{leg}_bpump_value": (-1e4, 1e4) for leg in ("dive", "climb", "surface")}}
# actuation of a leg (dive, climb, surface): use_pitch 0 the trim feedforward and LQR (dive, climb) or the
# safe set-point (surface); Slocum's 1 battery at pitch_value inches (M17), 2 pitch pitch_value rad set once
# by the battery, 3 pitch pitch_value rad held by the battery (servo); each with the pump at bpump_value cc
USE_PITCH = {0: "trim (native)", 1: "battery position (in)", 2: "pitch set once (rad)", 3: "pitch servo (rad)"}
# hold heading_deg (or steer to the waypoints); hold the fin at fin_deg; hold the roll drive (mu) at roll_deg;
# hold the roll at roll_deg by the roll drive
HEADING_MODES = ("heading", "fin", "battery_roll", "roll")
LATLON_FORM = "[lat_0, lon_0, lat_1, ...] (deg)"
STATE_KEYS = ("initial_waypoint",)     # a mission file's keys that may be given beside it: its state at the start


@dataclass(frozen=True)
class MissionConfig:
    """Mission set-points and limits. Angles deg, speed m/s, depths m, times s, rates Hz."""

    glide_angle_deg: float = 25.0       # glide path angle below (dive) / above (climb) the horizontal
    speed: float = 0.35                 # flow-relative speed
    heading_deg: float = 0.0            # heading, clockwise from north
    dive_depth: float = 100.0           # inflection depth of the dives
    dive_altitude: float = 0.0          # m above the sea floor (the altimeter): a dive turns there if not at
    #                                     dive_depth before; 0: not used
    climb_depth: float = 5.0            # inflection depth of the climbs
    cycles: int = 3                     # dive-climb cycles before SURFACE
    max_depth: float = 200.0            # hard limit: deeper -> ABORT
    sensor_timeout: float = 5.0         # imu, pressure or actuator_states older than this -> ABORT
    heading_schedule: tuple[float, ...] = ()   # flat [t_0, heading_0_deg, t_1, heading_1_deg, ...]
    max_turn_rate_deg: float = 0.8      # deg/s, turn rate limit of the heading loop (capped to what is feasible)
    heading_time_constant: float = 20.0  # s, heading error / turn rate of the heading loop
    control_rate: float = 1.0           # control updates per second: the LQR is designed for this period
    waypoints: tuple[float, ...] = ()   # flat [north_0, east_0, north_1, east_1, ...] m of the origin: steered to
    waypoints_latlon: tuple[float, ...] = ()   # or flat [lat_0, lon_0, lat_1, lon_1, ...] deg (needs the origin)
    arrival_radius: float = 100.0       # a waypoint is achieved within this (the glider's own estimate), m
    loop: bool = False                  # after the last waypoint, the first again (else surface for good)
    current_correction: str = "surface"  # none, or surface: steer against the last surfacing's current
    surface_every: float = 0.0          # s from the last surfacing (the mission start) to the next; 0: no timer
    surface_at_waypoint: bool = False   # surface at each waypoint achieved
    gps_wait: float = 60.0              # s at the surface after the first fix before diving again
    climb_altitude: float = 0.0         # m above the floor: a climb turns there if not at climb_depth before; 0: not
    hover_for: float = 0.0              # s: a dive or climb whose depth stays within HOVER_BAND this long ends; 0: not
    stall_for: float = 0.0              # s: a dive or climb slower than STALL_SPEED through the water this long ends
    initial_waypoint: int = -1          # the first steered to: -1 the first, -2 the closest, N waypoint N
    legs: int = 0                       # waypoint legs to run (then the list is done); 0: the list once or looped
    heading_mode: str = "heading"       # heading: hold heading_deg or steer to the waypoints; fin: hold fin_deg
    fin_deg: float = 0.0                # the fin (rudder) held with heading_mode fin
    roll_deg: float = 0.0               # the roll drive (battery_roll) or the roll (roll) held, deg
    dive_use_pitch: int = 0             # USE_PITCH: 0 the trim feedforward and LQR, 1-3 a Slocum's actuation
    dive_pitch_value: float = 0.0       # in (use_pitch 1) or rad (2, 3)
    dive_bpump_value: float = 0.0       # cc of the pump (> 0 buoyant) with use_pitch 1-3; clipped to its travel
    climb_use_pitch: int = 0
    climb_pitch_value: float = 0.0
    climb_bpump_value: float = 0.0
    surface_use_pitch: int = 0          # 0: the safe set-point (full buoyancy, mass aft)
    surface_pitch_value: float = 0.0
    surface_bpump_value: float = 0.0
    overtime: float = 0.0               # s: a mission longer than this aborts; 0: no limit
    samedepth_for: float = 0.0          # s: a dive or climb whose depth stays within HOVER_BAND this long aborts
    abort_stalled_for: float = 0.0      # s: slower than STALL_SPEED this long in a dive or climb aborts; 0: not
    max_waypoint_distance: float = 0.0  # m: further than this from the waypoint (its own estimate) aborts; 0: not
    surfaced_ago: float = 0.0           # s since the last surfacing began, at the start: the timer's head start
    initial_current: tuple[float, ...] = ()   # [north, east] m/s: the depth-averaged current known at the start
    file: str = ""                      # a Slocum mission (.mi) read into the keys above (glider_control.missionfile)
    origin: tuple[float, ...] = ()      # [latitude, longitude] deg of north = east = 0 (a mission file's positions)

    def __post_init__(self):
        for name, (lo, hi) in _RANGES.items():
            x = as_float(f"mission.{name}", getattr(self, name))
            if not lo <= x <= hi:
                raise ConfigError(f"mission.{name}", f"must be in [{lo:g}, {hi:g}]", x, fmt="g")
            object.__setattr__(self, name, x)
        if isinstance(self.cycles, bool) or not isinstance(self.cycles, int) or not 0 <= self.cycles <= 10000:
            raise ConfigError("mission.cycles", "must be an integer in [0, 10000]", self.cycles)
        if not self.climb_depth < self.dive_depth < self.max_depth:
            raise ConfigError("mission.dive_depth", f"must satisfy climb_depth < dive_depth < max_depth, "
                              f"got {self.climb_depth:g}, {self.dive_depth:g}, {self.max_depth:g}")
        schedule = flat_pairs("mission.heading_schedule", self.heading_schedule, "[t_0, heading_0_deg, t_1, ...]")
        if any(b < a for a, b in zip(schedule[0::2], schedule[2::2])) or any(t < 0 for t in schedule[0::2]):
            raise ConfigError("mission.heading_schedule", "times must be >= 0 and not decrease", schedule, fmt="")
        object.__setattr__(self, "heading_schedule", schedule)
        waypoints = flat_pairs("mission.waypoints", self.waypoints, "[north_0, east_0, north_1, ...] (m)")
        if any(abs(v) > MAX_RANGE for v in waypoints):
            raise ConfigError("mission.waypoints", f"must be within {MAX_RANGE:g} m of the origin", waypoints, fmt="")
        object.__setattr__(self, "waypoints", waypoints)
        object.__setattr__(self, "waypoints_latlon", flat_pairs("mission.waypoints_latlon", self.waypoints_latlon,
                                                                LATLON_FORM))
        for name, lo, hi in (("initial_waypoint", -2, 10000), ("legs", 0, 10 ** 6),
                             *((f"{leg}_use_pitch", 0, 3) for leg in ("dive", "climb", "surface"))):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise ConfigError(f"mission.{name}", f"must be an integer in [{lo}, {hi}]", value)
        for leg in ("dive", "climb", "surface"):
            mode, value = getattr(self, f"{leg}_use_pitch"), getattr(self, f"{leg}_pitch_value")
            bound = 5.0 if mode == 1 else 1.2
            if mode and not abs(value) <= bound:
                raise ConfigError(f"mission.{leg}_pitch_value", f"with {leg}_use_pitch {mode} ({USE_PITCH[mode]}) "
                                  f"must be in [{-bound:g}, {bound:g}]", value, fmt="g")
        origin = tuple(as_float("mission.origin", v) for v in self.origin) if hasattr(self.origin, "__len__") \
            and not isinstance(self.origin, str) else None
        if origin is None or len(origin) not in (0, 2) or origin and not (abs(origin[0]) < 90 and abs(origin[1]) <= 360):
            raise ConfigError("mission.origin", "must be [] or [latitude, longitude] (deg)", self.origin)
        object.__setattr__(self, "origin", origin)
        current = flat_pairs("mission.initial_current", self.initial_current, "[north, east] (m/s)")
        if len(current) not in (0, 2) or not all(abs(v) <= 5.0 for v in current):
            raise ConfigError("mission.initial_current", "must be [] or [north, east] within 5 m/s", current, fmt="")
        object.__setattr__(self, "initial_current", current)
        if not isinstance(self.file, str):
            raise ConfigError("mission.file", "must be the path of a Slocum mission file (.mi)", self.file)
        if self.heading_mode not in HEADING_MODES:
            raise ConfigError("mission.heading_mode", f"must be one of {', '.join(HEADING_MODES)}", self.heading_mode)
        if self.initial_waypoint >= max(1, len(self.waypoints) // 2):
            raise ConfigError("mission.initial_waypoint", f"must be -2, -1 or a waypoint's index below "
                              f"{len(self.waypoints) // 2}", self.initial_waypoint)
        for name in ("loop", "surface_at_waypoint"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"mission.{name}", "must be true or false", getattr(self, name))
        if self.current_correction not in CORRECTIONS:
            raise ConfigError("mission.current_correction", f"must be one of {', '.join(CORRECTIONS)}",
                              self.current_correction)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> "MissionConfig":
        """From a scenario's ``mission:`` mapping (or node parameters); unknown keys refused. With ``file``, the
        keys the Slocum mission sets (glider_control.missionfile.mission_keys) come from it; one of those also
        given here with a value other than its default is refused (change it in the file)."""
        values = dict(values or {})
        fields = {f.name: f.default for f in dataclasses.fields(cls)}
        for key in values:
            if key not in fields:
                raise ConfigError(f"mission.{key}", f"unknown key (allowed: {', '.join(sorted(fields))})")
        origin = values.get("origin") or None
        for source, compile_keys, advice in (
                ("file", lambda: mission_keys(read(values["file"]), origin)[0],
                 f"is set by the mission file {values.get('file')}: change it there"),
                ("waypoints_latlon", lambda: {"waypoints": _local_waypoints(values["waypoints_latlon"], origin)},
                 "is set by waypoints_latlon: give one or the other")):
            if not values.get(source):
                continue
            for key, value in compile_keys().items():
                if key in values and key in STATE_KEYS:
                    continue                        # the mission's state at its start (a forecast from logs)
                if key in values and not _same(values[key], fields[key]) and not _same(values[key], value):
                    raise ConfigError(f"mission.{key}", advice, values[key])
                values[key] = value
        return cls(**values)

    def replace(self, **changes: Any) -> "MissionConfig":
        """A validated copy with some fields changed."""
        return MissionConfig.from_mapping({**dataclasses.asdict(self), **changes})

    @property
    def gamma(self) -> float:
        """Glide path angle magnitude, rad."""
        return math.radians(self.glide_angle_deg)

    @property
    def resumes(self) -> bool:
        """Whether a surfacing may be a stop on the way (waypoints or a surfacing timer)."""
        return bool(self.waypoints) or self.surface_every > 0.0


def _same(a: Any, b: Any) -> bool:
    """Equal values, a list equal to a tuple of the same items."""
    sequences = all(isinstance(v, (list, tuple)) for v in (a, b))
    return tuple(a) == tuple(b) if sequences else a == b


def flat_pairs(key: str, value: Any, form: str) -> tuple[float, ...]:
    """A flat list of pairs of numbers (``form`` says them) as a tuple of floats; ConfigError naming ``key``."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) % 2:
        raise ConfigError(key, f"must be a flat list {form} of pairs", value)
    return tuple(as_float(key, v) for v in value)


def _local_waypoints(latlon, origin) -> list[float]:
    """Flat [north, east, ...] m of flat [lat, lon, ...] deg about ``origin`` (lat, lon); ConfigError naming
    mission.waypoints_latlon."""
    values = flat_pairs("mission.waypoints_latlon", latlon, LATLON_FORM)
    if not all(abs(lat) < 90.0 and abs(lon) <= 360.0 for lat, lon in zip(values[0::2], values[1::2])):
        raise ConfigError("mission.waypoints_latlon", "a waypoint must be on the globe: latitude within 90 deg, "
                          "longitude within 360", values, fmt="")
    if origin is None:
        raise ConfigError("mission.waypoints_latlon", "needs the scenario's origin {latitude, longitude} (deg)")
    north, east = local_from_geodetic(values[0::2], values[1::2], *origin)
    return [float(v) for pair in zip(north, east) for v in pair]


class Mission:
    """DIVE/CLIMB/SURFACE/ABORT from the measured depth; heading reference. ``lead`` depths in m."""

    def __init__(self, config: MissionConfig, dive_lead: float = 0.0, climb_lead: float = 0.0):
        self.config = config
        self.dive_lead, self.climb_lead = dive_lead, climb_lead
        self.heading_ref = math.radians(config.heading_deg)     # rad, clockwise from north
        self.state = MissionState.DIVE if config.cycles > 0 or config.resumes else MissionState.SURFACE
        self.reason = "mission start"
        self.final = self.state is MissionState.SURFACE     # a SURFACE the mission does not leave
        self.cycles_done = 0                                # in all (without waypoints: the mission's count)
        self.segment_cycles = 0                             # since the last surfacing
        self.surfacings = 0
        self._t_surfacing: float | None = None              # when the last surfacing began (the timer's zero)
        self._t_fix: float | None = None                    # the first fix of this surfacing
        self.transitions: list[tuple[float, MissionState, MissionState, str]] = []
        self._still: tuple[float, float] | None = None      # (t, depth) since when within HOVER_BAND (samedepth)
        self._still_leg: tuple[float, float] | None = None  # the same, from this leg's start (hover)
        self._moving: float | None = None                   # s: the last time at STALL_SPEED or faster
        self._moving_leg: float | None = None               # the same, from this leg's start (stall)
        self._t0: float | None = None
        self._next_entry = 0                                     # next heading_schedule pair

    def configure(self, config: MissionConfig, dive_lead: float, climb_lead: float) -> None:
        """New set-points (the state is kept); a changed heading_deg becomes the heading reference."""
        if config.heading_deg != self.config.heading_deg:
            self.heading_ref = math.radians(config.heading_deg)
        self.config = config
        self.dive_lead, self.climb_lead = dive_lead, climb_lead

    def _go(self, t: float, state: MissionState, reason: str) -> None:
        self._still_leg = self._moving_leg = None
        if state is MissionState.SURFACE:
            self._still = self._moving = None
        self.transitions.append((t, self.state, state, reason))
        LOG.info("t = %.1f s: %s -> %s (%s)", t, self.state.value, state.value, reason)
        self.state, self.reason = state, reason

    def abort(self, t: float, reason: str) -> None:
        """Go to ABORT (latched) unless already there."""
        if self.state is not MissionState.ABORT:
            self._go(t, MissionState.ABORT, reason)

    def surface(self, t: float, reason: str, final: bool = False) -> None:
        """Climb to the surface now (from a dive or climb): a stop on the way, or for good with ``final``."""
        if self.state in (MissionState.DIVE, MissionState.CLIMB):
            self.surfacings += 1
            self.segment_cycles, self._t_surfacing, self._t_fix = 0, t, None
            self.final = final
            self._go(t, MissionState.SURFACE, reason)

    def resume(self, t: float, reason: str) -> None:
        """From SURFACE (a stop or for good): DIVE now, the mission going on from where it was."""
        if self.state is MissionState.SURFACE:
            self.final = False
            self._go(t, MissionState.DIVE, reason)

    def time_to_surfacing(self, t: float) -> float | None:
        """s until the surfacing timer (``surface_every``) brings the glider up; None without a timer or when
        not diving or climbing."""
        if self.config.surface_every <= 0.0 or self.state not in (MissionState.DIVE, MissionState.CLIMB):
            return None
        start = self._t0 if self._t_surfacing is None else self._t_surfacing
        elapsed = self._since(t, t if start is None else start)
        return max(0.0, self.config.surface_every - elapsed)

    def _since(self, t: float, start: float) -> float:
        """s since the last surfacing began: from ``start`` (that surfacing, or the mission start, which counts
        surfaced_ago already)."""
        return t - start + (self.config.surfaced_ago if self._t_surfacing is None else 0.0)

    def surfaced(self, t: float) -> None:
        """A GPS fix at time t (s): on a stop at the surface the first one starts the gps_wait."""
        if self.state is MissionState.SURFACE and not self.final and self._t_fix is None:
            self._t_fix = t

    def update(self, t: float, depth: float, altitude: float | None = None, speed: float | None = None) -> MissionState:
        """Advance with the measured depth (m), altitude above the floor (m; None: none measured) and the
        estimated speed through the water (m/s; None: not known) at time t (s); returns the state."""
        c = self.config
        if self._t0 is None:
            self._t0 = t
        schedule = c.heading_schedule
        while 2 * self._next_entry < len(schedule) and schedule[2 * self._next_entry] <= t - self._t0:
            self.heading_ref = math.radians(schedule[2 * self._next_entry + 1])
            self._next_entry += 1
        if self.state is MissionState.SURFACE and not self.final:
            if self._t_fix is not None and t - self._t_fix >= c.gps_wait:
                self._go(t, MissionState.DIVE, f"{t - self._t_fix:.0f} s at the surface since the first fix")
            return self.state
        if self.state in (MissionState.SURFACE, MissionState.ABORT):
            return self.state
        since = self._since(t, self._t0 if self._t_surfacing is None else self._t_surfacing)
        self._still, self._still_leg = (ref if ref is not None and abs(depth - ref[1]) <= HOVER_BAND else (t, depth)
                                        for ref in (self._still, self._still_leg))
        still, still_leg = t - self._still[0], t - self._still_leg[0]
        if speed is None or speed >= STALL_SPEED or self._moving is None:
            self._moving = t
        if speed is None or speed >= STALL_SPEED or self._moving_leg is None:
            self._moving_leg = t
        stalled, stalled_leg = t - self._moving, t - self._moving_leg
        other = MissionState.CLIMB if self.state is MissionState.DIVE else MissionState.DIVE
        if depth > c.max_depth:
            self.abort(t, f"depth {depth:.1f} m beyond the hard limit {c.max_depth:g} m")
        elif c.overtime > 0.0 and t - self._t0 > c.overtime:
            self.abort(t, f"overtime: {t - self._t0:.0f} s since the mission started, the limit {c.overtime:g} s")
        elif c.samedepth_for > 0.0 and still >= c.samedepth_for:
            self.abort(t, f"same depth: within {HOVER_BAND:g} m of {self._still[1]:.1f} m for {still:.0f} s")
        elif c.abort_stalled_for > 0.0 and stalled >= c.abort_stalled_for:
            self.abort(t, f"stalled: slower than {STALL_SPEED:g} m/s through the water for {stalled:.0f} s")
        elif c.surface_every > 0.0 and since >= c.surface_every:
            self.surface(t, f"surfacing timer: {since:.0f} s since the last surfacing")
        elif c.stall_for > 0.0 and stalled_leg >= c.stall_for:
            self._go(t, other, f"stalled: slower than {STALL_SPEED:g} m/s for {stalled_leg:.0f} s")
        elif c.hover_for > 0.0 and still_leg >= c.hover_for:
            self._go(t, other, f"hover: within {HOVER_BAND:g} m of {self._still_leg[1]:.1f} m for {still_leg:.0f} s")
        elif self.state is MissionState.DIVE and depth >= c.dive_depth - self.dive_lead:
            self._go(t, MissionState.CLIMB, f"depth {depth:.1f} m: inflection for {c.dive_depth:g} m")
        elif self.state is MissionState.DIVE and c.dive_altitude > 0.0 and altitude is not None and \
                altitude <= c.dive_altitude + self.dive_lead:
            self._go(t, MissionState.CLIMB, f"altitude {altitude:.1f} m: inflection for {c.dive_altitude:g} m "
                                            f"above the floor")
        elif self.state is MissionState.CLIMB and c.climb_altitude > 0.0 and altitude is not None and \
                altitude >= c.climb_altitude - self.climb_lead and depth > c.climb_depth + self.climb_lead:
            self.cycles_done += 1
            self.segment_cycles += 1
            self._go(t, MissionState.DIVE, f"altitude {altitude:.1f} m: inflection for {c.climb_altitude:g} m "
                                           f"above the floor")
        elif self.state is MissionState.CLIMB:
            count = self.segment_cycles if c.waypoints else self.cycles_done      # the cycles that end in SURFACE
            last = c.cycles > 0 and count + 1 >= c.cycles
            if last and depth <= c.climb_depth:
                self.cycles_done += 1
                self.segment_cycles += 1
                self.surface(t, f"{self.segment_cycles if c.waypoints else self.cycles_done} cycles done",
                             final=not c.waypoints)
            elif not last and depth <= c.climb_depth + self.climb_lead:
                self.cycles_done += 1
                self.segment_cycles += 1
                self._go(t, MissionState.DIVE, f"depth {depth:.1f} m: inflection for {c.climb_depth:g} m")
        return self.state
