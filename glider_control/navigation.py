"""The glider's own navigation, as a real glider does it (no ROS, no truth): dead reckoning underwater, a
position reset and a new depth-averaged current at each surface fix, and the route it steers along.

Local horizontal frame: north and east (m) of the scenario's origin, velocities m/s, headings rad clockwise
from north (docs/controller.md, "Navigation", N1-N4).

- ``DeadReckoning``: position r = (north, east) advanced underwater by the flow-relative horizontal velocity
  u_h (the observer's, R(q) v: the heading, the pitch-derived speed) plus the current in use c (N1); each
  surface fix resets r, and the first fix after a dive gives the depth-averaged current of that dive,
  (fix - fix before the dive - integral of u_h dt) / (time between the two fixes) (N2): a Slocum's
  ``m_water_vx/vy``.
- ``corrected_heading``: the heading whose flow-relative velocity plus the current points at the waypoint (N3).
- ``Route``: waypoints switched when the glider's own estimate of the distance is within the arrival
  radius (N4), once through or in a loop.
- The position's uncertainty (N5): the GPS's at a fix, growing by DRIFT_RATE per s underwater.
"""
from __future__ import annotations

import math

import numpy as np

# current correction: none, the depth-averaged current of the last surfacing, or the estimator's current
# profile averaged over the planned yo
CORRECTIONS = ("none", "surface", "estimator")
MIN_DIVE = 60.0                     # s underwater between two fixes for a depth-averaged current from them
DRIFT_RATE = 0.05                   # m/s: how fast the dead reckoning's error grows underwater (N5; ours)


class DeadReckoning:
    """The glider's estimate of its horizontal position and of the depth-averaged current (N1, N2)."""

    def __init__(self, north: float = 0.0, east: float = 0.0):
        self.position = np.array([north, east], dtype=float)     # m, its own estimate
        self.odom = self.position.copy()                        # m, the same never reset by a fix (REP-105 odom)
        self.current = np.zeros(2)                              # m/s, the depth-averaged current it uses
        self.measured: list[tuple[float, float, np.ndarray]] = []   # (t0, t1 s, current m/s): each one measured
        self.last_fix: tuple[float, np.ndarray] | None = None   # (t s, (north, east) m) of the latest fix
        self._through_water = np.zeros(2)                       # m, integral of u_h dt since that fix
        self._underwater = 0.0                                  # s underwater since that fix

    def standard_deviation(self, fix_sigma: float) -> float:
        """m, of each horizontal coordinate of ``position`` (N5): ``fix_sigma`` (the GPS's) at a fix, growing
        by DRIFT_RATE per s underwater since."""
        return math.hypot(fix_sigma, DRIFT_RATE * self._underwater)

    def advance(self, dt: float, u_h: np.ndarray, underwater: bool, current: np.ndarray | None = None) -> None:
        """``dt`` s more at the flow-relative horizontal velocity ``u_h`` (north, east) m/s; underwater the
        position moves with u_h + the current in use (``current``, else the last measured), at the surface it
        waits for the next fix (N1)."""
        if not underwater:
            return
        u_h = np.asarray(u_h, dtype=float)
        step = (u_h + (self.current if current is None else current)) * dt
        self.position += step
        self.odom += step
        self._through_water += u_h * dt
        self._underwater += dt

    def fix(self, t: float, north: float, east: float) -> np.ndarray | None:
        """A GPS fix at time t (s): the position reset to it; after a dive of at least MIN_DIVE s since the
        previous fix, the new depth-averaged current (N2), returned; else None."""
        fix = np.array([north, east], dtype=float)
        measured = None
        if self.last_fix is not None and self._underwater >= MIN_DIVE:
            t0, fix0 = self.last_fix
            measured = (fix - fix0 - self._through_water) / (t - t0)
            self.current = measured
            self.measured.append((t0, t, measured))
        self.position = fix.copy()
        self.last_fix = (t, fix)
        self._through_water = np.zeros(2)
        self._underwater = 0.0
        return measured


def corrected_heading(position: np.ndarray, target: np.ndarray, current: np.ndarray, speed: float) -> float:
    """The heading (rad) whose flow-relative velocity of horizontal ``speed`` (m/s) plus ``current`` (north,
    east, m/s) points from ``position`` at ``target`` (N3): psi = beta - asin(c_perp / speed), with beta the
    bearing to the target and c_perp the current across it (to the right positive); a cross-current of the
    speed or more: 90 deg into it."""
    d = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    beta = math.atan2(d[1], d[0])
    across = np.array([-math.sin(beta), math.cos(beta)])      # unit vector 90 deg to the right of the bearing
    c_perp = float(np.asarray(current, dtype=float) @ across)
    return beta - math.asin(max(-1.0, min(1.0, c_perp / speed)))


class Route:
    """Waypoints (north, east) m, each achieved when the estimated distance to it is under ``radius`` m (N4);
    after the last: done, or the first again with ``loop``; done in any case after ``legs`` legs (0: no
    limit). The first steered to (``initial``): -1 the first, -2 the closest to the first position given to
    ``update``, N waypoint N."""

    def __init__(self, waypoints: np.ndarray, radius: float, loop: bool = False, legs: int = 0, initial: int = -1):
        self.waypoints = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        self.radius, self.loop, self.legs = float(radius), bool(loop), int(legs)
        self.index = max(initial, 0)       # the waypoint steered to
        self._closest = initial == -2      # chosen at the first update
        self.achieved: list[tuple[float, int, np.ndarray]] = []   # (t, index, estimated position) per switch

    @property
    def done(self) -> bool:
        return self.index >= len(self.waypoints) or 0 < self.legs <= len(self.achieved)

    @property
    def target(self) -> np.ndarray:
        return self.waypoints[self.index]

    def distance(self, position: np.ndarray) -> float:
        """m from ``position`` to the waypoint steered to."""
        return float(np.hypot(*(self.target - position)))

    def update(self, t: float, position: np.ndarray) -> bool:
        """Switch to the next waypoint if the one steered to is within the radius of ``position``; whether it
        switched."""
        if self._closest:
            self.index, self._closest = int(np.argmin(np.hypot(*(self.waypoints - position).T))), False
        if self.done or self.distance(position) >= self.radius:
            return False
        self.achieved.append((t, self.index, np.array(position, dtype=float)))
        self.index += 1
        if self.index >= len(self.waypoints) and self.loop:
            self.index = 0
        return True


class Navigator:
    """A mission's navigation (N1-N5): the dead reckoning, the GPS fixes it takes, the route and the heading
    to steer. ``config`` a MissionConfig (waypoints, arrival_radius, loop, legs, initial_waypoint,
    current_correction, surface_at_waypoint, max_waypoint_distance); ``launch_fix`` (north, east) m, taken
    as a fix at the first step. It drives a mission (glider_control.mission.Mission) through ``surface``,
    ``surfaced``, ``abort`` and ``heading_ref``."""

    def __init__(self, config, launch_fix: tuple[float, float] | None = None):
        self.config = config
        self.dead_reckoning = DeadReckoning()
        if config.initial_current:
            self.dead_reckoning.current = np.array(config.initial_current)
        self.route = Route(config.waypoints, config.arrival_radius, config.loop, config.legs,
                           config.initial_waypoint) if config.waypoints else None
        self._fix: tuple[float, float, float] | None = None     # a GPS fix (t, north, east) not yet taken
        self._launch_fix = launch_fix
        self._profile: tuple[np.ndarray, np.ndarray, float] | None = None   # (V_h m/s, dV_h/dz 1/s, at depth m)

    def on_gps(self, t: float, north: float, east: float) -> None:
        """A GPS fix (m of the origin) at time t (s), taken at the next ``take_fix``."""
        self._fix = (t, north, east)

    def take_fix(self, t: float, mission) -> None:
        """At each step: the launch fix (first step), and a new fix into the dead reckoning and the mission."""
        if self._launch_fix is not None:
            if self._fix is None:
                self._fix = (t, *self._launch_fix)
            self._launch_fix = None
        if self._fix is not None:
            self.dead_reckoning.fix(*self._fix)
            mission.surfaced(self._fix[0])
            self._fix = None

    def on_current(self, current: np.ndarray, G: np.ndarray, depth: float) -> None:
        """The estimator's current (NED m/s) at the glider at ``depth`` (m) and its flow gradient G (1/s): the
        current profile V_h(z) = V_h + dV_h/dz (z - depth) (N6)."""
        self._profile = (np.asarray(current, dtype=float)[:2].copy(), np.asarray(G, dtype=float)[:2, 2].copy(),
                         float(depth))

    def current(self, depth: float | None = None) -> np.ndarray:
        """The current in use (north, east m/s): with ``current_correction: estimator`` and an estimate, the
        profile at ``depth`` (m; None: averaged over the planned yo, the mid-depth of climb and dive depths,
        N6); else the depth-averaged current of the last surfacing (N2)."""
        if self.config.current_correction != "estimator" or self._profile is None:
            return self.dead_reckoning.current
        V, shear, z0 = self._profile
        z = 0.5 * (self.config.dive_depth + self.config.climb_depth) if depth is None else depth
        return V + shear * (z - z0)

    def set_route(self, waypoints: np.ndarray, loop: bool = False) -> None:
        """A new route ((n, 2) north, east m), from its first waypoint."""
        self.route = Route(waypoints, self.config.arrival_radius, loop)

    def steer(self, t: float, mission, speed: float) -> None:
        """With a route, while diving or climbing: the waypoint switch (a surfacing there, or for good after the
        last), the abort when too far, and the heading reference to the waypoint corrected for the current
        in use at the horizontal flow-relative ``speed`` (m/s)."""
        route, c = self.route, self.config
        if route is None:
            return
        position = self.dead_reckoning.position
        if c.max_waypoint_distance > 0.0 and route.distance(position) > c.max_waypoint_distance:
            mission.abort(t, f"{route.distance(position):.0f} m from waypoint {route.index}, beyond "
                             f"max_waypoint_distance {c.max_waypoint_distance:g} m")
            return
        if route.update(t, position):
            k = route.achieved[-1][1]
            if route.done:
                mission.surface(t, f"waypoint {k} achieved: the last", final=True)
                return
            if c.surface_at_waypoint:
                mission.surface(t, f"waypoint {k} achieved")
        current = np.zeros(2) if c.current_correction == "none" else self.current()
        mission.heading_ref = corrected_heading(position, route.target, current, speed)

    def status(self) -> dict:
        """The waypoint steered to (index, range m, bearing deg of the glider's own position), the current in
        use (north, east m/s)."""
        current = self.current()
        out = {"current_north": float(current[0]), "current_east": float(current[1])}
        if self.route is not None and not self.route.done:
            d = self.route.target - self.dead_reckoning.position
            out.update(waypoint=self.route.index, waypoint_range=float(np.hypot(*d)),
                       waypoint_bearing_deg=math.degrees(math.atan2(d[1], d[0])) % 360.0)
        return out
