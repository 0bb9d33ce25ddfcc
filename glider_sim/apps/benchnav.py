"""``glider-sim bench-nav [--flows F,...] [--corrections C,...] [--surface-every S,...] [--workers N] [--json FILE]``:
the navigation benchmark (docs/controller.md, "Navigation benchmark").

A box of four waypoints 2 km apart (north, east, south, west: (2000, 0), (2000, 2000), (0, 2000), (0, 0) m of
the start) flown by the default vehicle in 5-90 m yos over a 100 m floor, surfacing at each waypoint (60 s
after the first fix), arrival radius 100 m; in four waters -- ``still``, ``cross`` (a uniform 0.15 m/s
current to the east: across the north and south legs, along the others), ``tidal`` (an M2 current of 0.3
m/s amplitude to the east, 12.42 h) and ``eddy`` (the shipped gridded eddy, config/flows/eddy_grid.yaml) --
each with the three current corrections: ``none``, ``surface`` (the last surfacing's depth-averaged current)
and ``estimator`` (the flow estimator's current profile over the yo, N6); each with two surfacing plans, at
the waypoints only (``0``) and on an hourly timer as well (``3600``, the timed surfacing every Slocum mission
has). Per run, from the truth: the time
to complete the box (the last switch), the distance flown over the ground, the true miss distance at each
waypoint switch, the largest cross-track error (the true track from the segment between the waypoints it
flew from and to). Side by side in one run, printed and written to JSON.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from glider_estimation.config import EstimatorConfig
from glider_estimation.estimator import FlowEstimator
from glider_sim.apps.scenarios import check_scenario, scenario_controller
from glider_sim.apps.sweep import open_executor
from glider_sim.errors import ConfigError, NumericalError, OutsideDomain
from glider_sim.headless import run_scenario
from glider_sim.output import write_json
from glider_sim.scenario import parse_scenario
from glider_sim.share import share_dir

BOX = [2000.0, 0.0, 2000.0, 2000.0, 0.0, 2000.0, 0.0, 0.0]      # north, east m of the start
FLOWS = {"still": {"type": "uniform", "V": [0.0, 0.0, 0.0]},
         "cross": {"type": "uniform", "V": [0.0, 0.15, 0.0]},
         "tidal": {"type": "tidal", "V_mean": [0.0, 0.0, 0.0], "V_amp": [0.0, 0.3, 0.0], "period": 44712.0,
                   "phase": 0.0},
         "eddy": "eddy_grid"}
CORRECTIONS = ("none", "surface", "estimator")
PLANS = (0.0, 3600.0)     # s between timed surfacings (0: at the waypoints only)
DURATION = 64800.0       # s (18 h): a box not done by then is reported as not complete


def scenario_doc(flow: str, correction: str, surface_every: float = 0.0) -> dict:
    """The scenario of one run (module docstring); ``surface_every`` (s) adds timed surfacings."""
    return {"description": f"bench-nav: the 2 km box in {flow} water, current correction {correction}",
            "vehicle": "config/glider.yaml", "flow": FLOWS[flow], "bathymetry": {"type": "constant", "depth": 100.0},
            "initial": {"position": [0.0, 0.0, 1.0], "euler_deg": [0.0, -20.0, 0.0], "velocity": [0.3, 0.0, 0.0],
                        "velocity_frame": "relative_to_flow", "actuators": {"r_px": 0.0103, "mu": 0.0, "m_b": 1.25}},
            "actuators": {"mode": "controller"},
            "mission": {"glide_angle_deg": 25, "speed": 0.35, "dive_depth": 90.0, "climb_depth": 5.0, "cycles": 0,
                        "waypoints": BOX, "arrival_radius": 100.0, "surface_at_waypoint": True, "gps_wait": 60.0,
                        "current_correction": correction, "surface_every": surface_every},
            "duration": DURATION, "dt": 0.1, "output_rate": 0.2, "control_rate": 1.0, "estimator_rate": 10.0,
            "estimator": {"measurements_per_update": 5}, "seed": 0}


def cross_track(track: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) of each (north, east) of ``track`` from the segment a-b."""
    d = b - a
    s = np.clip(((track - a) @ d) / max(d @ d, 1e-12), 0.0, 1.0)
    return np.hypot(*(track - (a + s[:, None] * d)).T)


def fly(job: tuple[str, str, float]) -> dict:
    """One run's figures (module docstring)."""
    flow, correction, surface_every = job
    wall = time.perf_counter()
    scn = check_scenario(parse_scenario(scenario_doc(flow, correction, surface_every), share_dir() / "config" / "flows"))
    controller = scenario_controller(scn)
    estimator = None
    if correction == "estimator":
        config = EstimatorConfig.from_file(share_dir() / "config" / "estimator.yaml", scn.estimator or {})
        estimator = FlowEstimator(scn.model_params, config, water=scn.water)
    out = {"flow": flow, "correction": correction, "surface_every_s": surface_every}
    try:
        result = run_scenario(scn, controller, estimator, until=lambda: controller.state == "ABORT" or (
            controller.navigator.route.done and controller.state == "SURFACE"))
    except OutsideDomain as e:                       # the eddy's grid left behind
        return {**out, "error": e.reason, "wall_s": time.perf_counter() - wall}
    except (ConfigError, NumericalError) as e:       # said in the table, the other runs go on
        return {**out, "error": str(e), "wall_s": time.perf_counter() - wall}
    t, track = result.times, result.states[:, :2]
    route = controller.navigator.route
    waypoints = np.array(BOX).reshape(-1, 2)
    switches, previous, xte = [], np.zeros(2), 0.0
    t_prev = 0.0
    for t_k, k, estimate in route.achieved:
        true = track[np.argmin(np.abs(t - t_k))]
        leg = (t >= t_prev) & (t <= t_k)
        xte = max(xte, float(cross_track(track[leg], previous, waypoints[k]).max()))
        switches.append({"waypoint": int(k), "t_s": float(t_k), "miss_m": float(np.hypot(*(true - waypoints[k]))),
                         "estimate_error_m": float(np.hypot(*(true - estimate)))})
        previous, t_prev = waypoints[k], t_k
    done = route.done
    t_end = switches[-1]["t_s"] if done else float(t[-1])
    flown = track[t <= t_end]
    out.update(complete=done, waypoints_achieved=len(switches), time_h=t_end / 3600.0,
               distance_km=float(np.hypot(*np.diff(flown, axis=0).T).sum()) / 1000.0,
               switches=switches, max_miss_m=max((s["miss_m"] for s in switches), default=None),
               max_cross_track_m=xte, contacts=len(result.contacts), wall_s=time.perf_counter() - wall)
    return out


def table(rows: list[dict]) -> str:
    """The runs side by side, one line each."""
    lines = [f"{'water':<7}{'correction':<11}{'timer s':>8}{'done':>5}{'time h':>8}{'km':>7}{'max XTE m':>10}  miss at each switch (m)"]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['flow']:<7}{r['correction']:<11}{r['surface_every_s']:8.0f}  stopped: {r['error']}")
            continue
        misses = " ".join(f"{s['miss_m']:.0f}" for s in r["switches"]) or "-"
        lines.append(f"{r['flow']:<7}{r['correction']:<11}{r['surface_every_s']:8.0f}{'yes' if r['complete'] else 'no':>5}{r['time_h']:8.2f}"
                     f"{r['distance_km']:7.2f}{r['max_cross_track_m']:10.0f}  {misses}")
    return "\n".join(lines)


def _names(text: str, allowed, option: str) -> list[str]:
    names = [n for n in text.split(",") if n]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise ConfigError(option, f"must be a comma-separated list of {', '.join(allowed)}", text)
    return names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--flows", default=",".join(FLOWS), help=f"waters to fly (default all: {', '.join(FLOWS)})")
    parser.add_argument("--corrections", default=",".join(CORRECTIONS),
                        help=f"current corrections (default all: {', '.join(CORRECTIONS)})")
    parser.add_argument("--surface-every", default=",".join(f"{s:g}" for s in PLANS),
                        help="s between timed surfacings, comma-separated, 0: at the waypoints only "
                             f"(default {','.join(f'{s:g}' for s in PLANS)}: both plans)")
    parser.add_argument("--workers", type=int, default=2, help="runs in parallel (processes; default 2)")
    parser.add_argument("--json", help="also write the figures to this JSON file")


def _plans(text: str) -> list[float]:
    try:
        plans = [float(s) for s in text.split(",") if s]
    except ValueError:
        plans = []
    if not plans or not all(p == 0.0 or 60.0 <= p <= DURATION for p in plans):
        raise ConfigError("--surface-every", f"must be a comma-separated list of 0 or [60, {DURATION:g}] s", text)
    return plans


def main(args) -> int:
    jobs = [(f, c, s) for s in _plans(args.surface_every) for f in _names(args.flows, FLOWS, "--flows")
            for c in _names(args.corrections, CORRECTIONS, "--corrections")]
    if args.workers < 1:
        raise ConfigError("--workers", "must be at least 1", args.workers)
    with open_executor("process", min(args.workers, len(jobs))) as run:
        rows = run(fly, jobs)
    print(table(rows))
    if args.json:
        write_json(args.json, {"box_north_east_m": BOX, "duration_s": DURATION, "runs": rows})
    return 0
