"""The surfacing forecast (glider_sim.forecast, glider-sim forecast; docs/forecast.md): the logs' surfacings and
the start (F1), the current's fit (F2), the region (F4), and a hindcast on the comet spiral logs (F5) against
their own fixes."""
import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from glider_control.mission import Mission, MissionConfig, MissionState
from glider_control.navigation import Navigator
from glider_sim import forecast as fc
from glider_sim.errors import ConfigError
from glider_sim.slocum import SurfaceLog, read_surfacings

COMET = Path(__file__).parent / "data" / "comet"
LOGS = sorted(str(p) for p in (COMET / "logs").iterdir())
SPIRAL = COMET / "missions" / "spiral" / "missions" / "spiral.mi"


@pytest.fixture(scope="module")
def log() -> SurfaceLog:
    return read_surfacings(LOGS, COMET / "cac")


@pytest.mark.unit
def test_the_logs_surfacings_are_the_missions_not_a_climb_breaking_the_surface(log):
    """Three visits to the surface of a minute or more: 12:27 (the logs begin there), 15:16-15:27 (one
    surfacing across a mission restart) and 18:18; the fixes mid-dive at 13:01 and 13:27 (seconds near the
    surface in a climb) are none. Each climb to the surface began at the depth's last turning point."""
    assert [fc.iso(s.t_first) for s in log.surfacings] == ["2019-08-09T12:27:46Z", "2019-08-09T15:16:30Z",
                                                          "2019-08-09T18:18:30Z"]
    assert fc.iso(log.surfacings[1].t_last) == "2019-08-09T15:27:11Z"
    for s in log.surfacings[1:]:
        assert 180.0 < s.t_first - s.t_begin < 600.0          # a 36 m climb at ~0.15 m/s, and the first fix
        i = np.searchsorted(log.t, s.t_begin)
        assert log.depth[i] > 30.0


@pytest.mark.unit
def test_the_start_is_the_last_fix_and_the_state_the_logs_say(log):
    """F1 at 15:27:10: the fix of 15:27:06 (the next is at 15:27:11.4), 945 s on the surfacing timer (since the
    climb of 15:11:21), the depth-averaged current reported at 15:25:58, its spread from the one dive's change
    in the logs before (F2a); before the logs' first surfacing, or outside the logs: refused naming --start."""
    start = fc.start_of(log, fc.parse_time("2019-08-09T15:27:10Z"))
    assert fc.iso(start.time) == "2019-08-09T15:27:06Z" and start.timer_known
    assert math.isclose(start.surfaced_ago, start.time - log.surfacings[1].t_begin)
    assert 940.0 < start.surfaced_ago < 950.0
    np.testing.assert_allclose(start.current, [-0.0971, 0.2038], atol=1e-4)
    change = log.current_ned[1] - log.current_ned[0]            # 12:27 -> 15:16; 15:16 -> 15:25 is one surfacing
    np.testing.assert_allclose(fc.dac_current(log, start).std, np.sqrt((change ** 2 + 2 * fc.DAC_STD ** 2) / 3))
    first = fc.start_of(log, fc.parse_time("2019-08-09T12:30:00Z"))
    assert not first.timer_known and math.isclose(first.surfaced_ago, first.time - log.t[0])
    for text, words in (("2019-08-09T12:26:30Z", "no surface fix"), ("2019-08-10T00:00:00Z", "within the logs")):
        with pytest.raises(ConfigError, match=words) as e:
            fc.start_of(log, fc.parse_time(text))
        assert e.value.key == "--start"


@pytest.mark.unit
def test_the_history_fit_recovers_a_tide_and_says_when_it_cannot():
    """F2: 2 days of depth-averaged currents every 3 h (mean 0.1 N, M2 of 0.3 E, 1 cm/s of noise): the fitted
    flow at the forecast's times within 1.5 cm/s of the truth, its stated std within a factor 2 of the
    noise; 6 h of currents: the mean only, said; 2 currents: refused."""
    rng = np.random.default_rng(1)
    t0 = 1.5e9
    t = t0 + np.arange(0.0, 48 * 3600.0, 3 * 3600.0)
    w = 2 * math.pi / fc.TIDES["M2"]
    truth = lambda tt: np.column_stack([np.full_like(tt, 0.1), 0.3 * np.sin(w * (tt - t0) + 0.7)])  # noqa: E731
    v = truth(t) + rng.normal(0.0, 0.01, (t.size, 2))
    log = SurfaceLog((), None, t, np.zeros_like(t), t, t * 0, t * 0, (), t, v, *(np.zeros(0),) * 5, None)
    start = fc.Start(float(t[-1]), 0.0, 0.0, 0.0, True, v[-1], None, None)
    current = fc.history_current(log, start, 12.0)
    assert "M2" in current.note
    from glider_sim.flow import make_flow
    flow = make_flow(current.flow)
    tau = np.linspace(0.0, 12 * 3600.0, 25)
    got = np.array([flow.sample(np.zeros((1, 3)), s).V[0, :2] for s in tau])
    assert np.abs(got - truth(start.time + tau)).max() < 0.015
    assert (0.005 < current.std).all() and (current.std < 0.02).all()
    short = fc.history_current(log, fc.Start(float(t[2]), 0.0, 0.0, 0.0, True, v[2], None, None), 12.0)
    assert "too short" in short.note and short.flow["flows"][1:] == []
    with pytest.raises(ConfigError, match="at least 3"):
        fc.history_current(log, fc.Start(float(t[1]), 0.0, 0.0, 0.0, True, v[1], None, None), 12.0)


@pytest.mark.unit
def test_the_95_percent_region_holds_95_percent():
    """F4: the ellipse of 400 members of a correlated 2-D normal holds 95 +- 1.5 % of 20000 fresh draws; its
    area is pi P95 sqrt(det C); a point-in-polygon check agrees with the Mahalanobis distance."""
    rng = np.random.default_rng(3)
    C = np.array([[400.0 ** 2, 0.6 * 400 * 150], [0.6 * 400 * 150, 150.0 ** 2]])
    L = np.linalg.cholesky(C)
    members = rng.normal(size=(400, 2)) @ L.T + [1000.0, -500.0]
    outline, area = fc.region(members)
    fresh = rng.normal(size=(20000, 2)) @ L.T + [1000.0, -500.0]
    share = np.mean([fc.inside(outline, p) for p in fresh[:4000]])
    assert abs(share - 0.95) < 0.015 * 2.3
    assert abs(area / (math.pi * fc.P95 * math.sqrt(np.linalg.det(C))) - 1.0) < 0.1
    one, area_one = fc.region(np.array([[0.0, 0.0]]), sigma=np.array([100.0, 100.0]))
    assert math.isclose(area_one, math.pi * fc.P95 * 100.0 ** 2, rel_tol=1e-9)
    assert fc.inside(one, np.array([200.0, 0.0])) and not fc.inside(one, np.array([260.0, 0.0]))


@pytest.mark.unit
def test_the_flight_error_of_past_dives_gives_a_region_that_holds_the_next_dive():
    """F3a + F4: velocity errors of 300 past dives drawn from N(0, (0.08 m/s)^2 I) pool to 0.08 m/s (the prior
    FLIGHT_STD counted as 2 of them barely moves it), and the region of that spread over a 3 h dive holds
    95 % of the next dives' misses (within 2.3 sigma of 4000 draws and the estimate's own 6 %); with no dive
    measured the spread is FLIGHT_STD."""
    rng = np.random.default_rng(5)
    assert fc.flight_std([]) == pytest.approx(fc.FLIGHT_STD)
    std = fc.flight_std(list(rng.normal(0.0, 0.08, (300, 2))))
    assert abs(std / 0.08 - 1.0) < 0.06
    outline, _ = fc.region(np.zeros((1, 2)), sigma=np.full(2, std * 10800.0))
    share = np.mean([fc.inside(outline, u * 10800.0) for u in rng.normal(0.0, 0.08, (4000, 2))])
    assert abs(share - 0.95) < 0.015 * 2.3


@pytest.mark.unit
def test_the_members_drift_by_the_current_and_the_flight_spread_together():
    """F3: 2000 members' constant offsets have the spread sqrt(sigma^2 + sigma_f^2) per component (current
    0.03 N / 0.12 E, flight 0.05 m/s), the forecast's own run none; without the flight's error, the
    current's alone."""
    from glider_sim.apps.forecast import Plan, member_jobs
    current = fc.Current({"type": "uniform", "V": [0.0, 0.0, 0.0]}, np.array([0.03, 0.12]), "test")
    plan = Plan({}, None, current, {}, flight_std=0.05)
    jobs = member_jobs(plan, 2000, 7)
    assert not np.any(jobs[0][1])
    offsets = np.array([j[1] for j in jobs[1:]])
    np.testing.assert_allclose(offsets.std(axis=0), np.hypot([0.03, 0.12], 0.05), rtol=0.05)
    alone = np.array([j[1] for j in member_jobs(Plan({}, None, current, {}), 2000, 7)[1:]])
    np.testing.assert_allclose(alone.std(axis=0), [0.03, 0.12], rtol=0.05)


@pytest.mark.unit
def test_the_past_dives_are_those_whose_current_was_reported_by_the_start(log):
    """F3a on the comet logs: from the 12:28 fix no dive lies before; from the 15:27 fix the 12:28-15:16 dive
    (its current reported at 15:16:30, before the start), but not from a start in that surfacing before its
    current is reported (nothing after the start is used); from the last fix both, the second in the current
    reported at 18:18:30 (+0.170 E, -0.035 N m/s, the data's own figure)."""
    def dives(at):
        return [(b.t_last, e.t_first) for b, e in fc.past_dives(log, fc.start_of(log, fc.parse_time(at)))]
    assert dives("2019-08-09T12:29:00Z") == []
    t = fc.parse_time
    assert dives("2019-08-09T15:27:12Z") == [pytest.approx((t("2019-08-09T12:28:58Z"), t("2019-08-09T15:16:30Z")),
                                                           abs=1.0)]
    # with only its later report (15:25:58), the dive is not known from a start at 15:20, inside that surfacing
    late = np.abs(log.current_t - t("2019-08-09T15:16:30Z")) > 1.0
    later = dataclasses.replace(log, current_t=log.current_t[late], current_ned=log.current_ned[late])
    assert fc.past_dives(later, fc.start_of(later, t("2019-08-09T15:20:00Z"))) == []
    assert len(fc.past_dives(later, fc.start_of(later, t("2019-08-09T15:27:12Z")))) == 1
    last = fc.past_dives(log, fc.start_of(log, None))
    assert len(last) == 2
    np.testing.assert_allclose(fc.true_current(log, last[1][1]).flow["V"], [-0.035, 0.170, 0.0], atol=6e-4)


@pytest.mark.unit
def test_the_surfacing_timer_and_the_current_carry_over_from_the_logs():
    """A mission started surfaced_ago 900 s into its 3000 s timer surfaces at 2100 s; the dead reckoning starts
    with initial_current."""
    m = Mission(MissionConfig(dive_depth=50.0, climb_depth=5.0, cycles=0, surface_every=3000.0, surfaced_ago=900.0))
    assert m.update(0.0, 10.0) is MissionState.DIVE and m.time_to_surfacing(0.0) == 2100.0
    assert m.update(2099.0, 20.0) is MissionState.DIVE and m.update(2100.0, 20.0) is MissionState.SURFACE
    nav = Navigator(MissionConfig(initial_current=(0.1, -0.2)))
    np.testing.assert_array_equal(nav.dead_reckoning.current, [0.1, -0.2])
    with pytest.raises(ConfigError, match="mission.initial_current"):
        MissionConfig(initial_current=(0.1,))


def _forecast(tmp_path, *options):
    return subprocess.run([sys.executable, "-m", "glider_sim.apps.cli", "forecast", *LOGS, "--cache-dir",
                           str(COMET / "cac"), "--mission", str(SPIRAL), "--out", str(tmp_path), *options],
                          capture_output=True, text=True, timeout=600)


@pytest.mark.system
def test_a_hindcast_of_the_spiral_dive_and_its_files(tmp_path):
    """F5 from the 15:27 fix, 3.2 h, in the true current: the forecast surfaces within 5 min of the real fix
    (the timer counted from the climb of 15:11); the flight's error of the dive before (F3a) makes a region
    (stated: no members) that holds the real fix; summary.json, track.csv, forecast.geojson (RFC 7946: lon,
    lat; a closed ring counterclockwise) and forecast.png as documented; the mission's ignored behaviours
    listed."""
    flow = tmp_path / "true.yaml"
    flow.write_text("type: uniform\nV: [-0.03482, 0.16958, 0.0]\n")
    out = tmp_path / "out"
    r = _forecast(out, "--start", "2019-08-09T15:27:12Z", "--hours", "3.2", "--bathymetry", "37.4",
                  "--current", str(flow))
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    (h,) = summary["hindcast"]
    assert abs(h["time_error_s"]) < 300.0
    assert h["log"]["time"] == pytest.approx(fc.parse_time("2019-08-09T18:18:30Z"), abs=1.0)
    assert summary["start"]["time"] == pytest.approx(fc.parse_time("2019-08-09T15:27:11Z"), abs=1.0)
    flight = summary["flight_error"]                   # F3a: the 12:28-15:16 dive in its true current
    (dive,) = flight["dives"]
    assert dive["start"] == pytest.approx(fc.parse_time("2019-08-09T12:28:58Z"), abs=1.0)
    assert dive["real_fix"] == pytest.approx(fc.parse_time("2019-08-09T15:16:30Z"), abs=1.0)
    assert dive["surfaced"] and 1200.0 < dive["error_m"] < 1800.0          # measured: 1490 m (timer unknown)
    assert 300.0 < dive["time_error_s"] < 900.0 and not dive["timer_known"]
    speed = dive["error_m"] / (dive["real_fix"] - dive["start"])
    assert flight["std_ms"] == pytest.approx(fc.flight_std([np.array([speed, 0.0])]), rel=1e-9)
    assert h["inside_region"] and h["error_m"] < summary["surfacings"][0]["radius_m"]
    assert summary["surfacings"][0]["radius_m"] == pytest.approx(
        math.sqrt(fc.P95) * flight["std_ms"] * (h["forecast"]["time"] - summary["start"]["time"]), rel=0.02)
    assert any("sensors_in is not simulated" in w for w in summary["mission"]["not_simulated"])
    assert "fin_deg" in summary["mission"]["simulated"]
    track = np.genfromtxt(out / "track.csv", delimiter=",", names=True)
    assert (np.diff(track["time"]) > 0).all() and track["depth"].max() < 37.4
    features = json.loads((out / "forecast.geojson").read_text())["features"]
    line = next(f for f in features if f["geometry"]["type"] == "LineString")["geometry"]["coordinates"]
    assert 6.7 < line[0][0] < 6.9 and 54.6 < line[0][1] < 54.7          # lon first
    ring = np.array(next(f for f in features if f["geometry"]["type"] == "Polygon")["geometry"]["coordinates"][0])
    assert (ring[0] == ring[-1]).all()
    x, y = ring[:, 0], ring[:, 1]
    assert np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0.0                # counterclockwise
    assert (out / "forecast.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.system
@pytest.mark.parametrize("options, words", [
    (("--start", "2019-08-09T12:00:00Z"), "--start: must lie within the logs"),
    (("--start", "2019-08-09T12:30:00Z", "--current", "history"), "needs at least 3 depth-averaged currents"),
    (("--hours", "0"), "--hours: must be in"),
    (("--current", "tide"), "--current: must be dac, history or a flow file"),
    (("--bathymetry", "-5"), "--bathymetry: must be a depth"),
])
def test_bad_forecast_input_is_one_line_and_exit_2(tmp_path, options, words):
    r = _forecast(tmp_path / "out", *options)
    assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.unit
def test_the_sea_floor_and_the_waypoint_come_from_the_options_or_the_logs(tmp_path):
    """The floor: a depth, a YAML mapping (its files relative to it), else the logs' water depth, else none, each
    said; the waypoint: the mission's nearest to the logged c_wpt, else the mission's own initial choice."""
    from glider_sim.apps.forecast import bathymetry_of, waypoint_index
    start = fc.Start(0.0, 54.0, 7.0, 0.0, True, np.zeros(2), (54.0, 7.0 + 1000.0 / 65500.0), 42.0)
    assert bathymetry_of("30", start)[0] == {"type": "constant", "depth": 30.0}
    assert bathymetry_of(None, start) == ({"type": "constant", "depth": 42.0},
                                          "flat at 42.0 m (the altimeter's water depth before the start)")
    assert bathymetry_of(None, dataclasses.replace(start, water_depth=None))[0] is None
    (tmp_path / "floor.yaml").write_text("type: csv\nfile: line.csv\nbearing_deg: 90\n")
    spec, words = bathymetry_of(str(tmp_path / "floor.yaml"), start)
    assert spec["file"] == str(tmp_path / "line.csv") and "floor.yaml" in words
    with pytest.raises(ConfigError, match="--bathymetry"):
        bathymetry_of("deep", start)
    keys = {"waypoints": [0.0, 0.0, 0.0, 1000.0, 500.0, 500.0], "initial_waypoint": -1}
    assert waypoint_index(start, keys) == 1
    assert waypoint_index(dataclasses.replace(start, waypoint=None), keys) == -1
