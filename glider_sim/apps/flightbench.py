"""``glider-sim bench-flight [LOG ...] [--cache-dir DIR] [--json FILE]``: the published anchor on a real flight.

Runs gliderflight's steady-state Slocum flight model (Merckelbach et al. 2019; ``gliderflight 1.2.1``,
``SteadyStateCalibrate``) on the flight record of ``glider_sim.slocum`` (default: the ammonite log
dbdreader ships) and scores it with ``glider_sim.flightscore``: the same measured w (pressure rate with
in-situ density, 60 s running mean), the same samples (deeper than 10 m, more than 60 s from pumping).
Three runs: gliderflight's default drag and compressibility, its own calibration of Cd0, Vg and epsilon
on both legs, and that calibration fitted below 300 m and evaluated above. The row for this project's
model is left for ``glider-sim replay`` (issue 12 item 2) and reads "not yet run".
"""
from __future__ import annotations

import json
from pathlib import Path

import gliderflight
import numpy as np

from glider_sim import flightscore
from glider_sim.slocum import FlightRecord, read_flight, shipped_log

MG = 55.0                 # kg, glider mass of the published calibration (REAL_FLIGHTS.md); w sees only Vg - mg/rho
DEFAULTS = {"mg": MG, "Vg": 53.5e-3, "Cd0": 0.15, "epsilon": 5e-10}   # gliderflight's Cd0, epsilon; Vg published
FITTED = ("Cd0", "Vg", "epsilon")
SPLIT_DEPTH = 300.0       # m; the out-of-sample test fits deeper, evaluates shallower
NOT_YET_RUN = "not yet run"
# REAL_FLIGHTS.md, "How the anchor was scored", and the table of issue 12 (w RMS in cm/s)
PUBLISHED = {"default": {"dive": 3.0, "climb": 5.0},
             "calibrated": {"dive": 0.74, "climb": 0.97, "Cd0": 0.095, "Vg": 53.51e-3, "epsilon": 6.4e-10},
             "deep_fit_shallow_eval": {"all": 1.36}}


def _gliderflight(record: FlightRecord, w_log: np.ndarray, parameters: dict):
    """gliderflight's steady-state model on the record, in its units (pressure bar, buoyancy change cc),
    with ``w_log`` as the measured w it calibrates against."""
    model = gliderflight.SteadyStateCalibrate()
    model.define(**parameters)
    model.set_input_data(time=record.t, pressure=record.pressure / 1e5, pitch=record.pitch,
                         buoyancy_change=record.buoyancy_drive * 1e6, density=record.density, dhdt=w_log)
    return model


def _run(record: FlightRecord, w_log, name: str, fit=None, evaluate=None) -> dict:
    """One gliderflight row: default parameters (``fit`` None) or Cd0, Vg, epsilon calibrated on the
    samples ``fit``; scored on ``evaluate`` (default: every scored sample)."""
    model = _gliderflight(record, w_log, DEFAULTS)
    parameters = dict(DEFAULTS)
    if fit is not None:
        model.set_mask(~fit)                     # gliderflight's mask marks the samples left out
        parameters.update({k: float(v) for k, v in model.calibrate(*FITTED).items()})
    model.solve(model.input_data)
    return {"name": name, "parameters": parameters, **flightscore.score(record, model.wg, mask=evaluate)}


def bench(paths=None, cache_dir=None) -> dict:
    """The rows of the table: gliderflight default, calibrated on both legs, fitted deep / evaluated
    shallow; this project's slot empty."""
    paths = [str(p) for p in paths] if paths else [str(shipped_log())]
    record = read_flight(paths, cache_dir)
    w_log = flightscore.measured_w(record)[1]
    scored = flightscore.sample_mask(record)
    deep = record.depth > SPLIT_DEPTH
    rows = [_run(record, w_log, "gliderflight, default parameters"),
            _run(record, w_log, "gliderflight, calibrated on both legs", fit=scored),
            _run(record, w_log, f"gliderflight, fit below {SPLIT_DEPTH:g} m, evaluated above",
                 fit=scored & deep, evaluate=~deep)]
    return {"logs": paths, "buoyancy_sensor": record.buoyancy_sensor,
            "masks": {"min_depth_m": flightscore.MIN_DEPTH, "pump_margin_s": flightscore.PUMP_MARGIN,
                      "running_mean_s": flightscore.WINDOW, "pump_intervals_s": record.pump_intervals,
                      "scored_samples": int(scored.sum())},
            "gliderflight": rows, "published": PUBLISHED,
            "this_project": {"name": "this project, replay (glider-sim replay)", "status": NOT_YET_RUN}}


def _cm(value) -> str:
    return "-" if value is None else f"{value:.2f}"


def _parameters(p: dict) -> str:
    return f"Cd0 {p['Cd0']:.3f}, Vg {p['Vg'] * 1e3:.2f} l, epsilon {p['epsilon']:.2e} 1/Pa"


def table(result: dict) -> str:
    """The markdown table the command prints (and README carries); published: REAL_FLIGHTS.md."""
    default, calibrated, split = result["gliderflight"]
    pub = result["published"]
    lines = ["| model | parameters (mg 55 kg) | w RMS dive (cm/s) | w RMS climb (cm/s) | "
             "w bias dive / climb (cm/s) | published w RMS (cm/s) |", "|---|---|---|---|---|---|"]
    for row, published in ((default, f"{pub['default']['dive']} / {pub['default']['climb']}"),
                           (calibrated, f"{pub['calibrated']['dive']} / {pub['calibrated']['climb']}")):
        lines.append(f"| {row['name']} | {_parameters(row['parameters'])} | {_cm(row['dive']['w_rms_cm_s'])} | "
                     f"{_cm(row['climb']['w_rms_cm_s'])} | {_cm(row['dive']['w_bias_cm_s'])} / "
                     f"{_cm(row['climb']['w_bias_cm_s'])} | {published} |")
    lines.append(f"| {split['name']} | {_parameters(split['parameters'])} | "
                 f"{_cm(split['all']['w_rms_cm_s'])} (both legs) | | {_cm(split['all']['w_bias_cm_s'])} | "
                 f"{pub['deep_fit_shallow_eval']['all']} |")
    lines.append(f"| {result['this_project']['name']} | | {NOT_YET_RUN} | {NOT_YET_RUN} | | |")
    return "\n".join(lines)


def add_arguments(parser) -> None:
    parser.add_argument("logs", nargs="*", metavar="LOG",
                        help="Slocum files (default: dbdreader's ammonite-2008-028-01-000.mbd)")
    parser.add_argument("--cache-dir", help="folder of the mission's Slocum cache (.cac) files")
    parser.add_argument("--json", help="also write the numbers to this JSON file")


def main(args) -> int:
    result = bench(args.logs, args.cache_dir)
    print(f"{', '.join(Path(p).name for p in result['logs'])}: {result['masks']['scored_samples']} samples scored "
          f"(deeper than {flightscore.MIN_DEPTH:g} m, more than {flightscore.PUMP_MARGIN:g} s from pumping), "
          f"w against its {flightscore.WINDOW:g} s running mean; buoyancy drive {result['buoyancy_sensor']}")
    print(table(result))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0
