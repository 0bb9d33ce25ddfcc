"""The headless command line: a scenario end to end to CSV, one-line errors with exit code 2, bench JSON."""
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from glider_sim.headless import CSV_COLUMNS
from glider_sim.share import share_dir

SCENARIO = share_dir() / "config" / "scenarios" / "open_loop_glide.yaml"


def glider_sim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "glider_sim.apps.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def short_scenario(tmp_path, **changes):
    doc = yaml.safe_load(SCENARIO.read_text())
    doc.update({"duration": 60, **changes})
    path = tmp_path / "scn.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("model", ["full", "dynamic_particle", "kinematic_particle"])
def test_run_writes_the_documented_csv(tmp_path, model):
    out = tmp_path / "run.csv"
    r = glider_sim("run", short_scenario(tmp_path), "--out", out, "--model", model)
    assert r.returncode == 0, r.stderr
    header = out.read_text().splitlines()[0].split(",")
    assert header == CSV_COLUMNS
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (61, len(CSV_COLUMNS))
    assert np.all(np.isfinite(table))
    assert np.all(np.diff(table[:, 3]) > 0)                  # diving: depth grows
    assert np.allclose(np.linalg.norm(table[:, 4:8], axis=1), 1.0)


@pytest.mark.parametrize("change,key", [
    ({"duration": -5}, "duration"),
    ({"flow": {"type": "whirlpool"}}, "flow.type"),
    ({"initial": {"euler_deg": [0, 1]}}, "initial.euler_deg"),
    ({"vehicle_overrides": {"m_p": -1}}, "vehicle_overrides.m_p"),
    ({"actuators": {"mode": "schedule", "schedule": [[0, {"r_px": 0.5}]]}}, "actuators.schedule[0][1].r_px"),
    ({"dtt": 0.1}, "scenario.dtt"),
    ({"dt": 0.7}, "dt"),
])
def test_a_bad_scenario_gets_one_line_naming_the_key_and_exit_2(tmp_path, change, key):
    r = glider_sim("run", short_scenario(tmp_path, **change), "--out", tmp_path / "x.csv")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert key in lines[0]


def test_a_run_that_blows_up_is_one_line_and_exit_1(tmp_path):
    doc = yaml.safe_load(SCENARIO.read_text())
    doc["initial"]["angular_velocity"] = [1e100, 0.0, 0.0]     # finite, so valid; the first step overflows
    r = glider_sim("run", short_scenario(tmp_path, initial=doc["initial"]), "--out", tmp_path / "x.csv")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "non-finite state in the step after t = 0.000 s" in r.stderr


def test_an_initial_speed_beyond_any_gliders_is_one_line_and_exit_1(tmp_path):
    doc = yaml.safe_load(SCENARIO.read_text())
    doc["initial"]["velocity"] = [1e100, 0.0, 0.0]             # finite, so valid; unphysical from the start
    r = glider_sim("run", short_scenario(tmp_path, initial=doc["initial"]), "--out", tmp_path / "x.csv")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "unphysical state at t = 0.000 s: the glider moves at 1e+100 m/s through the water" in r.stderr
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("change, message", [
    # the particle's glide: this set-point has no trim on the small-alpha branch
    ({"initial": {"actuators": {"r_px": -0.03, "mu": 0.0, "m_b": 1.25}}, "--model": "kinematic_particle"},
     "no trim on the small-alpha branch"),
])
def test_a_numerical_failure_is_one_line_and_exit_1(tmp_path, change, message):
    model = change.pop("--model", "full")
    r = glider_sim("run", short_scenario(tmp_path, **change), "--out", tmp_path / "x.csv", "--model", model)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr


def test_a_missing_scenario_file_is_one_line_too(tmp_path):
    r = glider_sim("run", tmp_path / "nope.yaml")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "nope.yaml" in r.stderr


def test_bench_writes_its_numbers(tmp_path):
    out = tmp_path / "bench.json"
    r = glider_sim("bench", "--scenario", short_scenario(tmp_path), "--json", out)
    assert r.returncode == 0, r.stderr
    numbers = json.loads(out.read_text())
    for key in ("rhs_us_single", "rhs_us_batch41_per_state", "realtime_factor_default"):
        assert numbers[key] > 0 and key in r.stdout
    assert len(numbers["realtime_factor_runs"]) == 3
    assert abs(numbers["realtime_factor_default"] - max(numbers["realtime_factor_runs"])) < 0.1   # the fastest
