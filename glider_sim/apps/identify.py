"""``glider-sim identify LOG... [--cache-dir DIR] [--vehicle BASE] [--fit LEGS] [--fit-on open-loop|restarted]
[--restart-window MIN] --out V.yaml [--report DIR]``.

Least squares (glider_sim.flightmodel.identify) of the replay on the fitted samples, for the parameters such
data determines (``--parameters``, default all of flightmodel.FITTABLE): first the vertical ones on w
(against the log's 60 s running mean), pitch and a weak depth term (drag K_D0, displaced mass mbar,
hull_compressibility, the buoyancy engine's arm r_b_x, the battery mapping's scale, offset and pressure
trim (M17), the pitch moment K_M; the search starts where the replay's mean pitch matches the log's), then
the lateral ones on those and roll and turn rate (the attitude sensor's roll_bias, the hull's lateral trim
r_rb_y, the fin's rudder_offset and yaw moment K_MR_delta; M19). The residual function is the full model's
replay itself (RK4, 0.5 s steps; open loop, or with ``--fit-on restarted`` restarted at each leg), not a
reduced model, so the reported numbers are the full model's. Each parameter is printed with its standard
error (from the Jacobian, one independent sample per 60 s window); a parameter whose standard error exceeds
its value, and the lift K_L and the alpha^2 drag K_D had they been fitted, are reported as not determined.
A result whose trim at +-25 deg (0.3 m/s, or the nearest speed within the travel) is not open-loop stable is
refused (one line, exit 1) and nothing is written. ``--fit``: a Python slice over the dive and climb legs in
time order (``0:6``), ``files:STEM,...`` or ``deep`` / ``shallow`` (below / above half the maximum depth);
default every leg; the other samples are evaluated out of sample.
Output: a vehicle file in the form of config/vehicles/*.yaml (the base file with the fitted values put
in, each commented with its standard error), and with ``--report DIR`` ``DIR/summary.json``:
``{"parameters": {NAME: {"value", "std"}}, "fit": S, "evaluate": S, "not_determined": {...}}`` with S the
replay summary (glider-sim replay: open loop, and restarted under ``"restarted"``) over the fitted and the
other samples, and DIR's replay files.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import yaml

from glider_control.feedback import linearise
from glider_control.trim import TrimInfeasible, glide_trim
from glider_sim import flightmodel, output
from glider_sim.apps import replay
from glider_sim.checks import check_output
from glider_sim.errors import ConfigError, NumericalError
from glider_sim.params import GliderParams
from glider_sim.slocum import read_flight

STABILITY_SPEED = 0.3                 # m/s, the trims checked (as test_vehicles: +-25 deg at 0.3 m/s)
STABILITY_ANGLES = (25.0, -25.0)      # deg, glide path angle (dive, climb)
NEUTRAL_MODE = 1e-6                   # 1/s: the heading's zero eigenvalue (a symmetry), left out


def slowest_mode(params: GliderParams) -> tuple[float, float, float]:
    """(the largest real part of the linearised plant's eigenvalues, 1/s; the glide angle, deg, and speed, m/s,
    of the trim where it is) over the trims at STABILITY_ANGLES, at STABILITY_SPEED or, beyond the travel
    there, at the nearest feasible trim (the heading's zero mode left out). In the constant column of the
    vehicle's ``rho``. NumericalError if there is no trim at all."""
    worst = (-math.inf, 0.0, 0.0)
    for gamma in STABILITY_ANGLES:
        try:
            trim = glide_trim(params, STABILITY_SPEED, math.radians(gamma))
        except TrimInfeasible as e:
            if e.nearest is None:
                raise NumericalError(f"the identified vehicle has no trim at {gamma:+g} deg: {e}") from None
            trim = e.nearest
        eig = np.linalg.eigvals(linearise(params, trim)[0])
        worst = max(worst, (float(eig[np.abs(eig) > NEUTRAL_MODE].real.max()), gamma, trim.V))
    return worst


def not_determined(result: flightmodel.Identified) -> dict[str, str]:
    """The directions the data does not pin down: fitted parameters with a standard error beyond their value,
    and the probes (lift and the lift/drag split) likewise had they been fitted."""
    out = {n: f"std {result.std[n]:.3g} exceeds |value| {abs(v):.3g}" for n, v in result.values.items()
           if not result.std[n] < abs(v)}
    for name, probe in result.probes.items():
        if not probe["std_if_fitted"] < abs(probe["value"]):
            out[name] = (f"not fitted: its std had it been fitted {probe['std_if_fitted']:.3g} exceeds its value "
                         f"{probe['value']:.3g} (w and pitch do not fix the lift/drag split)")
    return out


def vehicle_text(base_text: str, params: GliderParams, result: flightmodel.Identified, header: str) -> str:
    """The base vehicle file with each fitted key's value replaced (commented with its std) and the keys it
    lacks appended to its ros__parameters; ``header`` (comment lines) in front."""
    flat = params.flat()
    keys = {n: flightmodel.COMPONENTS.get(n, (n, None))[0] for n in result.values}
    lines = base_text.splitlines()
    for name, key in keys.items():
        value = flat[key]
        comment = f"# identified: {result.values[name]:.6g} +- {result.std[name]:.2g} (glider-sim identify)"
        pattern = re.compile(rf"^(\s+){re.escape(key)}:")
        at = [i for i, line in enumerate(lines) if pattern.match(line)]
        if at:
            lines[at[0]] = f"{pattern.match(lines[at[0]]).group(1)}{key}: {value!r}  {comment}"
        else:
            lines.append(f"    {key}: {value!r}  {comment}")
    return header + "\n".join(lines) + "\n"


IDENTIFIED = re.compile(r"^\s+(\w+):\s*(\S.*?)\s+# identified: (\S+) \+- (\S+) \(glider-sim identify\)")


def identified(text: str) -> dict[str, tuple[float, float]]:
    """The fitted parameters of a vehicle file ``vehicle_text`` wrote: name (FITTABLE: a component's own name)
    -> (value, standard error)."""
    out = {}
    for line in text.splitlines():
        if (m := IDENTIFIED.match(line)) is None:
            continue
        key, value, std = m.group(1), float(m.group(3)), float(m.group(4))
        names = [n for n, (k, _) in flightmodel.COMPONENTS.items() if k == key]
        out[key if not names else min(names, key=lambda n: abs(
            yaml.safe_load(m.group(2))[flightmodel.COMPONENTS[n][1]] - value))] = (value, std)
    return out


def add_arguments(parser) -> None:
    replay.add_log_arguments(parser)
    parser.add_argument("--vehicle", help="the base vehicle file or shipped name (default as for replay: "
                        "slocum_1000m for an oil-bladder log, slocum_g2_200m for a pump log)")
    parser.add_argument("--fit", help="the legs fitted (default all, nothing evaluated): a Python slice over the "
                        "dive and climb legs in time order (0:6), files:STEM,... (the legs of those files, named "
                        "without extension), or deep / shallow (below / above half the maximum depth); the other "
                        "legs are evaluated")
    parser.add_argument("--parameters", default=",".join(flightmodel.FITTABLE),
                        help=f"comma-separated parameters to fit (default all: {', '.join(flightmodel.FITTABLE)})")
    parser.add_argument("--max-nfev", type=int, default=flightmodel.MAX_NFEV,
                        help=f"the least squares' budget of residual evaluations (default {flightmodel.MAX_NFEV})")
    parser.add_argument("--fit-on", choices=("open-loop", "restarted"), default="open-loop",
                        help="the replay the least squares fits: open loop from the first submerged sample (default), "
                             "or restarted from the log at each leg (--restart-window)")
    replay.add_restart_argument(parser)
    parser.add_argument("--out", required=True, help="the identified vehicle file to write")
    parser.add_argument("--report", help="folder for summary.json and the replay's files")


def main(args) -> int:
    if args.report is not None:
        check_output("--report", args.report, folder=True)
    if args.max_nfev < 1:
        raise ConfigError("--max-nfev", "must be at least 1", args.max_nfev)
    restart = replay.restart_of(args)
    names = [n.strip() for n in args.parameters.split(",") if n.strip()]
    flightmodel.check_fit_names(names)
    record = read_flight(args.logs, args.cache_dir)
    fit, evaluate, described = flightmodel.select(record, args.fit)
    base_path = replay.vehicle_path(args.vehicle, record)
    result = flightmodel.identify(record, replay.load_vehicle(base_path), names, fit, args.max_nfev,
                                  restart if args.fit_on == "restarted" else None)
    rate, gamma, speed = slowest_mode(result.params)
    if not rate < 0.0:
        raise NumericalError(f"the identified vehicle is dynamically unstable: eigenvalue {rate:+.3g} 1/s at its "
                             f"{gamma:+g} deg, {speed:.2f} m/s trim (K_M {result.params.vehicle.K_M:.4g}); not written")
    for name in names:
        print(f"{name}: {result.values[name]:.6g} +- {result.std[name]:.2g}")
    undetermined = not_determined(result)
    sv = np.array(result.singular_values)
    print(f"fit on {described}: {result.samples} samples, {result.nfev} replays of the search; singular values of "
          f"the scaled Jacobian (with K_L, K_D) {sv.max():.3g} ... {sv.min():.3g}")
    for name, why in undetermined.items():
        print(f"not determined: {name}: {why}")
    print(f"trims stably at +-25 deg (slowest mode {rate:.3g} 1/s, at {gamma:+g} deg, {speed:.2f} m/s)")
    header = (f"# Identified by glider-sim identify on {', '.join(Path(p).name for p in args.logs)}, fit on "
              f"{described}, from {base_path.name} (its comments kept below).\n# Not determined by this data: "
              f"{', '.join(undetermined) or 'none'}.\n")
    rep = flightmodel.replay(record, result.params)
    restarted = flightmodel.replay(record, result.params, rep.water, restart)
    scores = {"fit": replay.both(rep, restarted, fit), "evaluate": replay.both(rep, restarted, evaluate)}
    report = {"parameters": {n: {"value": result.values[n], "std": result.std[n]} for n in names}, **scores,
              "not_determined": undetermined, "probes": result.probes, "fit_on": described, "fitted_replay": args.fit_on,
              "singular_values": result.singular_values}
    output.check_finite(report, f"{args.report or args.out} (the identification's report)")
    Path(args.out).write_text(vehicle_text(base_path.read_text(), result.params, result, header))
    if replay.load_vehicle(Path(args.out)) != result.params:
        raise NumericalError(f"{args.out}: the written vehicle file does not read back as the identified vehicle")
    for part, summary in scores.items():
        print(f"{part}:\n{replay.describe(summary)}")
    if args.report is not None:
        replay.write(rep, restarted, Path(args.report), report)
    print(f"-> {args.out}" + (f", {args.report}/summary.json" if args.report else ""))
    return 0
