"""The glider's own navigation (glider_control.navigation) and a mission along waypoints (docs/controller.md,
"Navigation", N1-N4): dead reckoning and the depth-averaged current from fixes, the current-corrected
heading, the route's switches, the surfacings on the way; and a closed-loop flight to two waypoints in a
cross-current, scored against the truth."""
import math

import numpy as np
import pytest

from glider_control.mission import Mission, MissionConfig, MissionState
from glider_control.navigation import MIN_DIVE, DeadReckoning, Route, corrected_heading
from glider_sim.apps.scenarios import scenario_controller
from glider_sim.errors import ConfigError
from glider_sim.headless import run_scenario
from glider_sim.scenario import load_scenario

pytestmark = pytest.mark.unit

DIVE, CLIMB, SURFACE = MissionState.DIVE, MissionState.CLIMB, MissionState.SURFACE


def test_a_dive_between_two_fixes_measures_the_current_it_drifted_in():
    """N2: a glider flying 0.3 m/s through the water at 40 deg for 1800 s in a current (0.04, -0.12) m/s
    (which it does not know) dead-reckons without it; the fix at the end resets its position and gives the
    current exactly; surface drift between fixes after it (no dive) gives no new current."""
    true_current = np.array([0.04, -0.12])
    u_h = 0.3 * np.array([math.cos(math.radians(40.0)), math.sin(math.radians(40.0))])
    nav = DeadReckoning()
    assert nav.fix(0.0, 10.0, 20.0) is None                       # the first fix: no dive before it
    truth = np.array([10.0, 20.0])
    for _ in range(1800):
        nav.advance(1.0, u_h, underwater=True)
        truth = truth + (u_h + true_current) * 1.0
    assert np.allclose(nav.position, [10.0, 20.0] + u_h * 1800.0)  # N1 with the current in use (zero)
    measured = nav.fix(1900.0, *truth)                             # 100 s on the way up and afloat
    assert np.allclose(measured, true_current * 1800.0 / 1900.0)   # over the time between the fixes
    assert np.allclose(nav.position, truth) and np.allclose(nav.current, measured)
    nav.advance(30.0, u_h, underwater=False)                       # afloat: no dead reckoning
    assert nav.fix(1930.0, *(truth + 3.0)) is None and np.allclose(nav.position, truth + 3.0)
    nav.advance(MIN_DIVE - 1.0, u_h, underwater=True)              # too short a dive for a current
    assert nav.fix(2000.0, *truth) is None and np.allclose(nav.current, measured)
    assert [(t0, t1) for t0, t1, _ in nav.measured] == [(0.0, 1900.0)]


@pytest.mark.parametrize("bearing_deg", [0.0, 50.0, 135.0, -100.0])
@pytest.mark.parametrize("current", [(0.0, 0.0), (0.1, 0.0), (-0.05, 0.2), (0.0, -0.25)])
def test_the_corrected_heading_makes_good_the_bearing(bearing_deg, current):
    """N3: the flow-relative velocity at the corrected heading plus the current points at the target (no
    velocity across the bearing, ahead along it) for currents up to 0.25 m/s against 0.3 m/s of speed."""
    beta = math.radians(bearing_deg)
    target = 1000.0 * np.array([math.cos(beta), math.sin(beta)])
    psi = corrected_heading(np.zeros(2), target, np.array(current), 0.3)
    ground = 0.3 * np.array([math.cos(psi), math.sin(psi)]) + current
    across = np.array([-math.sin(beta), math.cos(beta)])
    assert abs(ground @ across) < 1e-12 and ground @ target > 0.0
    if current == (0.0, 0.0):
        assert math.isclose(psi, beta, abs_tol=1e-12)


def test_a_cross_current_beyond_the_speed_is_met_at_90_degrees():
    psi = corrected_heading(np.zeros(2), np.array([1000.0, 0.0]), np.array([0.0, 0.5]), 0.3)
    assert math.isclose(psi, -math.pi / 2)                         # target north, current east: head west


def test_the_route_switches_on_the_estimated_distance_once_or_in_a_loop():
    """N4: within the radius of the waypoint steered to (the glider's own estimate), the next; after the
    last, done, or the first again with loop."""
    route = Route(np.array([0.0, 100.0, 100.0, 100.0]), radius=20.0)
    assert not route.update(0.0, np.array([0.0, 79.0]))            # 21 m short
    assert route.update(1.0, np.array([0.0, 81.0])) and route.index == 1
    assert route.update(2.0, np.array([85.0, 95.0])) and route.done
    loop = Route(np.array([0.0, 100.0, 100.0, 100.0]), radius=20.0, loop=True)
    for t, p in enumerate(([0.0, 90.0], [95.0, 100.0], [5.0, 100.0])):
        assert loop.update(float(t), np.array(p))
    assert loop.index == 1 and not loop.done and [a[1] for a in loop.achieved] == [0, 1, 0]


def test_surfacings_on_the_way_wait_for_the_fix_then_dive_again():
    """With waypoints: a surfacing after each 2 cycles, none for good; at the surface gps_wait (40 s) from the
    first fix, then DIVE; the surfacing timer (500 s from the last surfacing) climbs out mid-dive."""
    m = Mission(MissionConfig(dive_depth=50.0, climb_depth=10.0, cycles=2, waypoints=(1e3, 0.0), gps_wait=40.0,
                              surface_every=500.0))
    t = 0.0
    for depth in (50.0, 10.0, 50.0, 10.0):                          # two cycles
        t += 60.0
        m.update(t, depth)
    assert m.state is SURFACE and not m.final and m.reason == "2 cycles done"
    assert m.update(300.0, 0.2) is SURFACE                          # no fix yet: it waits
    m.surfaced(310.0)
    m.surfaced(330.0)                                               # the first fix counts
    assert m.update(349.0, 0.2) is SURFACE and m.update(350.0, 0.2) is DIVE
    assert m.update(600.0, 30.0) is DIVE                            # 360 s since the last surfacing (240)
    assert m.update(741.0, 30.0) is SURFACE and m.reason.startswith("surfacing timer: 501 s")
    m.surface(742.0, "a waypoint", final=True)                      # already at the surface: unchanged
    assert not m.final and m.surfacings == 2


def test_without_waypoints_the_mission_ends_as_before():
    """No waypoints, no timer: the cycles end in SURFACE for good, a fix changes nothing."""
    m = Mission(MissionConfig(dive_depth=50.0, climb_depth=10.0, cycles=1))
    m.update(0.0, 50.0)
    assert m.update(60.0, 10.0) is SURFACE and m.final
    m.surfaced(70.0)
    assert m.update(10_000.0, 0.1) is SURFACE


@pytest.mark.parametrize("key, value, words", [
    ("waypoints", (1.0, 2.0, 3.0), "flat list [north_0, east_0, north_1, ...] (m) of pairs"),
    ("waypoints", (1.0, float("nan")), "mission.waypoints"),
    ("waypoints", (3e7, 0.0), "within 2e+07 m of the origin"),
    ("current_correction", "estimator2", "must be one of none, surface"),
    ("loop", 1, "must be true or false"),
    ("arrival_radius", 0.5, "must be in [1, 100000]"),
    ("gps_wait", -1.0, "must be in [0, 86400]"),
])
def test_bad_navigation_keys_are_refused_naming_the_key(key, value, words):
    with pytest.raises(ConfigError) as e:
        MissionConfig(**{key: value})
    assert f"mission.{key}" in str(e.value) and words in str(e.value)


@pytest.fixture(scope="module")
def cross_current_flight(tmp_path_factory):
    """A 5-60 m yo to two waypoints 1.5 km apart (north, then east) in a 0.1 m/s current to the east,
    surfacing every 2 cycles (30 s after the first fix), with the current correction of the last surfacing."""
    return cross_current(tmp_path_factory.mktemp("nav") / "waypoints.yaml", "cycles: 2, waypoints: [1500.0, 0.0, "
                         "1500.0, 1500.0]", 10000.0)


def cross_current(path, mission: str, duration: float):
    """(scenario, controller, result) of the default vehicle diving at 25 deg, 0.35 m/s, 5-60 m, in a uniform
    0.1 m/s current to the east, with the mission keys ``mission`` (YAML, arrival radius 100 m, 30 s at the
    surface after a fix)."""
    path.write_text(f"""
vehicle: config/glider.yaml
flow: {{type: uniform, V: [0.0, 0.10, 0.0]}}
initial: {{position: [0.0, 0.0, 1.0], euler_deg: [0.0, -20.0, 0.0], velocity: [0.3, 0.0, 0.0],
          velocity_frame: relative_to_flow, actuators: {{r_px: 0.0103, mu: 0.0, m_b: 1.25}}}}
actuators: {{mode: controller}}
mission: {{glide_angle_deg: 25, speed: 0.35, dive_depth: 60, climb_depth: 5, arrival_radius: 100, gps_wait: 30,
          {mission}}}
duration: {duration}
dt: 0.1
output_rate: 1.0
control_rate: 1.0
""")
    scn = load_scenario(path)
    controller = scenario_controller(scn)
    return scn, controller, run_scenario(scn, controller=controller)


def test_a_flight_to_two_waypoints_in_a_cross_current(cross_current_flight):
    """Each surfacing measures the 0.1 m/s current, its dead reckoning since the last fix within 10 m (within
    0.6 cm/s over the 1630 s between two surfacings of 2 cycles, 1.4 over the last 440 s, its dive cut short
    by the last waypoint and ended in the steep climb to the surface); the waypoints switch where the glider's
    own estimate is within 100 m, the true position then within 110 m of the waypoint (the target: 200 m);
    after the last the glider surfaces for good; it never dives below 60 m + 5 % or leaves the water."""
    scn, controller, result = cross_current_flight
    measured = controller.navigator.dead_reckoning.measured
    assert len(measured) >= 4
    for t0, t1, current in measured:
        assert np.hypot(*(current - [0.0, 0.10])) * (t1 - t0) < 10.0, (t0, t1, current)
    waypoints = np.array(scn.mission["waypoints"]).reshape(-1, 2)
    assert [k for _, k, _ in controller.navigator.route.achieved] == [0, 1]
    for t, k, estimate in controller.navigator.route.achieved:
        true = result.states[np.searchsorted(result.times, t), :2]
        assert np.hypot(*(estimate - waypoints[k])) < 100.0
        assert np.hypot(*(true - waypoints[k])) < 110.0, (k, true)
    assert controller.mission.state is SURFACE and controller.mission.final
    assert controller.mission.reason == "waypoint 1 achieved: the last"
    resumed = [tr for tr in controller.mission.transitions if tr[1] is SURFACE and tr[2] is DIVE]
    assert len(resumed) == controller.mission.surfacings - 1 >= 3
    assert result.states[:, 2].max() < 63.0 and result.states[:, 2].min() > -0.3


def test_the_estimators_current_profile_is_used_over_the_planned_yo():
    """N6: with current_correction estimator, the current in use is the estimator's profile -- at the measured
    depth for the dead reckoning, at the yo's mid-depth for the steering; before an estimate, and with the other
    corrections, the last surfacing's."""
    from glider_control.navigation import Navigator
    config = MissionConfig(waypoints=(1000.0, 0.0), dive_depth=90.0, climb_depth=10.0,
                           current_correction="estimator")
    nav = Navigator(config)
    nav.dead_reckoning.current = np.array([0.01, 0.02])
    assert np.allclose(nav.current(), [0.01, 0.02])
    G = np.zeros((3, 3))
    G[0, 2], G[1, 2] = 0.002, -0.001                      # dV_north/dz, dV_east/dz
    nav.on_current(np.array([0.1, 0.05, 0.0]), G, depth=20.0)
    assert np.allclose(nav.current(), [0.1 + 0.002 * 30.0, 0.05 - 0.001 * 30.0])   # at 50 m
    assert np.allclose(nav.current(depth=80.0), [0.1 + 0.002 * 60.0, 0.05 - 0.001 * 60.0])
    surface = Navigator(config.replace(current_correction="surface"))
    surface.on_current(np.array([0.1, 0.05, 0.0]), G, depth=20.0)
    assert np.allclose(surface.current(), [0.0, 0.0])


def test_a_run_stops_at_the_first_row_its_condition_holds():
    """run_scenario(until=...): the run ends at the first output row at which ``until()`` is true (here the
    first climb), checked physical to its last row like a whole run."""
    scn = load_scenario("config/scenarios/default.yaml")
    controller = scenario_controller(scn)
    result = run_scenario(scn, controller=controller, until=lambda: controller.state == "CLIMB")
    t_climb = next(t for t, a, b, _ in controller.mission.transitions if b is CLIMB)
    assert result.times[-1] == pytest.approx(math.ceil(t_climb * scn.output_rate) / scn.output_rate)
    assert result.mission_states[-1] == "CLIMB" and "CLIMB" not in result.mission_states[:-1]
    assert result.times[-1] < scn.duration


def test_an_uncertain_estimator_current_is_not_used():
    """Controller.on_current: a current known to CURRENT_STD_MAX steers; a vaguer one (the estimator before
    its first dive closed by fixes: 1 m/s), a covariance not provided (-1) or a non-finite one does not."""
    from glider_control.controller import CURRENT_STD_MAX, Controller
    scn = load_scenario("config/scenarios/default.yaml")
    controller = Controller(scn.model_params, MissionConfig.from_mapping({**scn.mission,
                                                                          "current_correction": "estimator"}))
    controller.on_pressure(0.0, 101325.0 + 1025.0 * 9.81 * 20.0)
    G = np.zeros((3, 3))
    for covariance in (np.eye(3), -np.eye(3), np.full((3, 3), np.nan)):
        controller.on_current(0.0, [0.1, 0.2, 0.0], G, covariance)
        assert np.allclose(controller.navigator.current(), 0.0)        # still the (unmeasured) surfacing's
    controller.on_current(0.0, [0.1, 0.2, 0.0], G, np.eye(3) * (0.9 * CURRENT_STD_MAX) ** 2)
    assert np.allclose(controller.navigator.current(), [0.1, 0.2])


def test_a_leg_flown_before_any_fix_drifts_by_the_current_it_could_not_know(tmp_path):
    """Before its first surfacing a glider knows no current (a uniform one leaves no trace in attitude, depth
    or actuators, T2): on a 1 km leg north in a 0.1 m/s current to the east, no surfacing before the switch,
    the glider switches where its own estimate is within the radius and its true position is then off that
    estimate by the drift V t (288 m here, to within its dead reckoning's own error over the leg: 10 m, as in
    the cross-current flight above; measured 0.9 m); after the fix at the waypoint it measures the current
    (the bench-nav box's first switch, docs/controller.md)."""
    scn, controller, result = cross_current(tmp_path / "blind.yaml", "cycles: 0, waypoints: [1000.0, 0.0], "
                                            "surface_at_waypoint: true", 6000.0)
    (t, k, estimate), = controller.navigator.route.achieved
    true = result.states[np.searchsorted(result.times, t), :2]
    assert np.hypot(*(estimate - [1000.0, 0.0])) < 100.0
    assert np.hypot(*(true - estimate - np.array([0.0, 0.10]) * t)) < 10.0, (t, true, estimate)
    assert np.hypot(*(true - [1000.0, 0.0])) > 250.0                # the miss: no correction could have known
    (_, _, current), = controller.navigator.dead_reckoning.measured
    assert np.hypot(*(current - [0.0, 0.10])) < 0.005
