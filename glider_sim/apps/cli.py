"""``glider-sim``: the headless command line (no ROS needed).

    glider-sim run SCENARIO.yaml --out run.csv [--model full|dynamic_particle|kinematic_particle] [--duration S]
    glider-sim bench [--json FILE]
    glider-sim estimate SCENARIO.yaml --out est.csv      (the flow-gradient filter on simulated data)
    glider-sim estimate LOG... [--cache-dir DIR] [--vehicle V.yaml] --out DIR   (the filter on a real flight)
    glider-sim compare SCENARIO.yaml --out DIR           (full vs particle models)
    glider-sim sweep SWEEP.yaml --out table.csv          (a parameter grid in parallel)
    glider-sim bench-nav [--flows F,..] [--corrections C,..] [--workers N] [--json FILE]
                                                        (the navigation benchmark: a 2 km box)
    glider-sim bench-flight [LOG ...] [--cache-dir DIR] [--fit SPLIT] [--dynamic] [--json FILE]
                                                        (gliderflight and the replay on a Slocum log)
    glider-sim replay LOG... [--cache-dir DIR] [--vehicle V.yaml] [--restart-window MIN] --out DIR
                                                        (a Slocum flight through the model)
    glider-sim identify LOG... [--cache-dir DIR] [--vehicle BASE.yaml] [--fit LEGS] [--fit-on open-loop|restarted]
                       --out V.yaml [--report DIR]
    glider-sim forecast LOG... --mission M.mi [--start TIME] [--hours H] [--current dac|history|FLOW] [--members N]
                       --out DIR                        (where a deployed glider will surface)
    glider-sim bench-forecast [LOG...] [--members N] [--json FILE]    (the forecast's hindcasts and speed)
    glider-sim log2bag LOG... [--cache-dir DIR] [--vehicle V.yaml] [--storage mcap|sqlite3] --out BAGDIR

Every command checks the whole scenario at start-up (glider_sim.apps.scenarios: also its mission and
estimator blocks) and its options. A bad scenario or option gets one line naming the key, and exit code 2
(glider_sim.errors.ConfigError); a numerical failure (a state that blows up or leaves the water, a trim that
does not converge, a mass matrix that is not positive definite: glider_sim.errors.NumericalError) one line,
and exit code 1.
"""
from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from glider_sim.apps.scenarios import scenario_controller
from glider_sim.checks import ArgumentParser, check_output
from glider_sim.errors import ConfigError, NonFiniteOutput, NumericalError, OutsideDomain
from glider_sim.bathymetry import flat
from glider_sim.apps import benchforecast, benchnav, compare, estimate, flightbench, forecast, identify, log2bag, replay, sweep
from glider_sim.apps.scenarios import load_checked
from glider_sim.apps.particle import run_particle
from glider_sim.output import write_json
from glider_sim.headless import CSV_COLUMNS, csv_rows, run_scenario, write_csv
from glider_sim.scenario import Scenario, default_scenario_path, load_scenario, resolve_scenario, with_duration
from glider_sim.share import resolve, share_dir
from glider_sim.water import make_water

MODELS = ("full", "dynamic_particle", "kinematic_particle")
RUNS = 3                 # whole-scenario runs of ``bench``; it reports the fastest and lists them all


def run_full(scn: Scenario) -> np.ndarray:
    """The CSV table of the full model over the scenario (closed loop if the scenario says so); each touch of
    the sea floor one line on stdout."""
    result = run_scenario(scn, controller=scenario_controller(scn))
    for t0, t1, north, east, depth in result.contacts:
        until = "the end" if t1 is None else f"t = {t1:.1f} s"
        print(f"sea floor touched at t = {t0:.1f} s, N {north:.1f} m, E {east:.1f} m, CB depth {depth:.2f} m; "
              f"on it until {until}")
    return csv_rows(result, scn)


def cmd_run(args) -> int:
    scn = load_scenario(args.scenario)            # checked whole by check_options
    if args.duration is not None:
        scn = with_duration(scn, args.duration)
    if args.model == "full":
        table = run_full(scn)
    else:
        table = run_particle(scn, args.model)[1]
    write_csv(args.out, table)
    last = table[-1]
    print(f"{args.model}: {scn.duration:g} s simulated, {len(table)} rows -> {args.out}; "
          f"final position N {last[1]:.1f} m, E {last[2]:.1f} m, depth {last[3]:.1f} m, "
          f"energy {last[CSV_COLUMNS.index('energy')]:.0f} J")
    return 0


PROFILE = {"type": "profile", "file": "config/water/stratified.csv"}   # the water column ``bench`` also times
# what ``bench`` also times the scenario with: a route of two waypoints in a loop and a sea floor 30 m below its
# dives, the altimeter turning a dive 10 m above it (the navigation's and the floor's cost)
NAVIGATION = {"waypoints": [2000.0, 500.0, 0.0, 0.0], "loop": True, "dive_altitude": 10.0}
NAVIGATION_FLOOR = 30.0      # m below the mission's dive_depth


def _realtime_factors(scn: Scenario) -> list[float]:
    """Simulated s per wall s of RUNS whole runs of a scenario, after a warm-up; each run's controller is made
    (its trims solved) before the clock starts."""
    run_full(dataclasses.replace(scn, duration=10 * scn.dt))   # warm up the whole loop
    walls = []
    for _ in range(RUNS):
        controller = scenario_controller(scn)
        t0 = time.perf_counter()
        csv_rows(run_scenario(scn, controller=controller), scn)
        walls.append(time.perf_counter() - t0)
    return [scn.duration / w for w in walls]


def bench(scenario_path: Path) -> dict:
    """Benchmark numbers: RHS cost (single state, and per state in a batch of 41) and the real-time
    factor (simulated s per wall s) of a whole scenario run, the fastest of RUNS (each listed); the
    same run in the stratified column ``PROFILE`` (W1-W3), and with waypoints and a sea floor
    (``NAVIGATION``), and their costs relative to the scenario's."""
    import timeit

    from glider_sim.model import N_INPUT, derivative, water_at_vehicle
    scn = load_scenario(scenario_path)
    x = scn.x0
    fs1 = scn.flow.sample(x[None, :3], 0.0)
    u1 = np.zeros(N_INPUT)
    X41 = np.tile(x, (41, 1))
    X41[:, 7] += np.linspace(-0.01, 0.01, 41)
    fs41 = scn.flow.sample(X41[:, :3], 0.0)
    u41 = np.zeros((41, N_INPUT))
    W1, W41 = (water_at_vehicle(scn.water, X, scn.params, 0.0) for X in (x[None], X41))   # as the plant gives it
    derivative(x, u1, fs1, scn.params, W1)      # compile / load the kernel before timing
    n = 20000
    single = min(timeit.repeat(lambda: derivative(x, u1, fs1, scn.params, W1), number=n, repeat=3)) / n
    nb = 2000
    batch = min(timeit.repeat(lambda: derivative(X41, u41, fs41, scn.params, W41), number=nb, repeat=3)) / nb
    factors = _realtime_factors(scn)
    water = make_water(PROFILE, share_dir(), scn.params.vehicle.g, scn.params.vehicle.rho)
    profile_factors = _realtime_factors(dataclasses.replace(scn, water=water))
    navigation = dataclasses.replace(scn, mission={**scn.mission, **NAVIGATION}, floor=flat(
        float(scn.mission.get("dive_depth", 100.0)) + NAVIGATION_FLOOR))
    navigation_factors = _realtime_factors(navigation)
    best, best_profile = max(factors), max(profile_factors)   # the least disturbed run, as timeit takes
    return {"rhs_us_single": single * 1e6, "rhs_us_batch41_per_state": batch * 1e6 / 41,
            "realtime_factor_default": best, "scenario": str(scenario_path),
            "dt": scn.dt, "duration": scn.duration, "wall_s": scn.duration / best,
            "realtime_factor_runs": [round(f, 1) for f in factors],
            "realtime_factor_profile": best_profile, "profile": PROFILE["file"],
            "realtime_factor_profile_runs": [round(f, 1) for f in profile_factors],
            "profile_cost_percent": 100.0 * (best / best_profile - 1.0),
            "realtime_factor_navigation": max(navigation_factors),
            "realtime_factor_navigation_runs": [round(f, 1) for f in navigation_factors],
            "navigation_cost_percent": 100.0 * (best / max(navigation_factors) - 1.0)}


def cmd_bench(args) -> int:
    result = bench(Path(args.scenario) if args.scenario else default_scenario_path())
    for key, value in result.items():
        print(f"{key}: {value:.4g}" if isinstance(value, float) else f"{key}: {value}")
    if args.json:
        write_json(args.json, result)
    return 0


def main(argv=None) -> int:
    parser = ArgumentParser(prog="glider-sim", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run a scenario headless and write a CSV")
    p.add_argument("scenario")
    p.add_argument("--out", default="run.csv")
    p.add_argument("--model", choices=MODELS, default="full")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("bench", help="benchmark the model and the default scenario")
    p.add_argument("--json", help="also write the numbers to this JSON file")
    p.add_argument("--scenario", help="scenario to time (default: config/scenarios/default.yaml)")
    p.set_defaults(func=cmd_bench)
    _add_external(sub)
    args = parser.parse_args(argv)
    try:
        check_options(args)
        # floating-point overflow on the way to a blow-up is not warned of line by line: every row a command
        # writes is checked (non-finite or unphysical: NumericalError), so the failure is one line
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            return args.func(args)
    except ConfigError as e:
        print(f"glider-sim: error: {e}", file=sys.stderr)
        return 2
    except (OutsideDomain, NonFiniteOutput) as e:   # a grid left behind, a NaN not written: the message says where
        print(f"glider-sim: error: {e}", file=sys.stderr)
        return 1
    except NumericalError as e:        # valid input on which the numerics failed (e.g. 1e100 m/s)
        print(f"glider-sim: error: {e} (check the scenario's initial state and vehicle_overrides)",
              file=sys.stderr)
        return 1


# where each command writes: (option attribute, a folder?)
_OUTPUTS = {"run": ("out", False), "estimate": ("out", False), "compare": ("out", True), "sweep": ("out", False),
            "bench": ("json", False), "bench-flight": ("json", False), "bench-nav": ("json", False), "bench-forecast": ("json", False), "replay": ("out", True),
            "identify": ("out", False), "forecast": ("out", True)}


def check_options(args) -> None:
    """Refuse at start-up what a command would fail on later: a scenario that is not valid as a whole
    (also the blocks the command does not run) and an output it cannot write."""
    if args.command == "estimate":
        estimate.inputs(args)                     # one scenario, or the list of Slocum logs
    scenario = getattr(args, "scenario", None)
    if scenario is not None and not isinstance(scenario, list):
        # every file argument as given, else relative to the share dir; a bare name is a shipped one
        args.scenario = str(resolve_scenario(scenario, "scenario" if args.command != "bench" else "--scenario"))
        load_checked(args.scenario)
    if getattr(args, "sweep", None) is not None:
        args.sweep = str(resolve(args.sweep, "sweep", "sweep"))
    if getattr(args, "config", None) is not None:
        args.config = str(resolve(args.config, "--config"))
    attr, folder = _OUTPUTS.get(args.command, (None, False))
    folder = folder or isinstance(scenario, list)            # estimate on logs writes a folder
    if attr and getattr(args, attr, None) is not None and not getattr(args, "bench", False):
        check_output(f"--{attr}", getattr(args, attr), folder)


def _add_external(sub) -> None:
    """Subcommands implemented next to the code they run (estimator, comparison study)."""
    p = sub.add_parser("compare", help="full vs particle models on one scenario")
    compare.add_compare_arguments(p)
    p.set_defaults(func=compare.compare_main)
    p = sub.add_parser("sweep", help="run a parameter grid of a scenario in parallel")
    sweep.add_sweep_arguments(p)
    p.set_defaults(func=sweep.sweep_main)
    # (name, module with add_arguments and main, help, whether its docstring's first paragraph describes it)
    for name, module, text, described in (
            ("estimate", estimate, "run the flow-gradient filter on a scenario's simulated sensors", False),
            ("bench-nav", benchnav, "the navigation benchmark: a 2 km box in four waters, three current corrections",
             False),
            ("bench-forecast", benchforecast, "the forecast's hindcasts on Slocum logs, beside dead reckoning, and "
                                              "its speed", False),
            ("forecast", forecast, "where a deployed glider will surface: its mission from its last fix", True),
            ("bench-flight", flightbench, "gliderflight's flight model and this project's replay on a Slocum log",
             False),
            ("replay", replay, "a Slocum flight log through the full model, driven by its actuators", True),
            ("identify", identify, "fit a vehicle file to a Slocum flight log (w, pitch, roll, turn rate)", True),
            ("log2bag", log2bag, "a Slocum flight log as the simulator's topics in a rosbag2 bag", True)):
        p = sub.add_parser(name, help=text, description=module.__doc__.split("\n\n")[0] if described else None)
        module.add_arguments(p)
        p.set_defaults(func=module.main)

if __name__ == "__main__":
    sys.exit(main())
