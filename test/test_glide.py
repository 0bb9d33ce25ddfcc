"""Open-loop steady glides from held set-points (MODEL.md section 8) and their drift in a uniform current."""
import numpy as np
import pytest
import yaml

from glider_sim.integrate import Plant
from glider_sim.model import NU, POS, VEL
from glider_sim.scenario import parse_scenario, run_scenario
from glider_sim.share import share_dir

SCENARIO = share_dir() / "config" / "scenarios" / "open_loop_glide.yaml"

# MODEL.md section 8, net mass +0.25 kg, 25 deg below the horizontal: V, alpha, pitch, r_px (stated digits)
TABLE_25 = {"V": 0.372, "alpha_deg": 3.5, "pitch_deg": -21.5, "r_px": 0.0103}


def settle(flow=None, climb=False):
    doc = yaml.safe_load(SCENARIO.read_text())
    if flow is not None:
        doc["flow"] = flow
    if climb:   # the mirror image from 300 m: mass forward -> aft, heavy -> light, nose up
        doc["initial"]["position"] = [0.0, 0.0, 300.0]
        doc["initial"]["euler_deg"] = [0.0, 15.0, 0.0]
        doc["initial"]["actuators"] = {"r_px": -0.0103, "mu": 0.0, "m_b": 0.75}
    scn = parse_scenario(doc, SCENARIO.parent)
    res = run_scenario(scn)
    x, t = res.states[-1], res.times[-1]
    terms = Plant(scn.params, scn.flow).terms(t, x, res.setpoints[-1])
    return scn, res, terms


@pytest.mark.parametrize("climb", [False, True])
def test_open_loop_glide_settles_on_the_model_md_trim(climb):
    scn, res, terms = settle(climb=climb)
    x = res.states[-1]
    assert np.abs(terms.xdot[0, NU]).max() < 1e-6                          # steady: accelerations ~ 0
    Xdot = terms.xdot[0, POS]
    gamma = np.degrees(np.arctan2(Xdot[2], np.hypot(Xdot[0], Xdot[1])))     # below the horizontal
    pitch = np.degrees(np.arcsin(-2 * (x[4] * x[6] - x[3] * x[5])))
    sign = -1 if climb else 1
    assert terms.V[0] == pytest.approx(TABLE_25["V"], abs=0.001)
    assert gamma == pytest.approx(sign * 25.0, abs=0.1)
    assert np.degrees(terms.alpha[0]) == pytest.approx(sign * TABLE_25["alpha_deg"], abs=0.05)
    assert pitch == pytest.approx(sign * TABLE_25["pitch_deg"], abs=0.05)
    # a realistic Slocum-class glide (issue 2): 0.25-0.45 m/s at 20-35 deg
    assert 0.25 < terms.V[0] < 0.45 and 20 < abs(gamma) < 35


def test_the_same_glide_in_a_uniform_current_drifts_by_exactly_the_current():
    V_u = [0.15, -0.1, 0.0]
    _, still, t_still = settle()
    _, moving, t_moving = settle(flow={"type": "uniform", "V": V_u})
    assert np.abs(t_moving.v_r - t_still.v_r).max() < 1e-9                 # same flow-relative glide
    ground_still = t_still.xdot[0, POS]
    ground_moving = t_moving.xdot[0, POS]
    assert np.abs(ground_moving - ground_still - V_u).max() < 1e-9
    assert np.abs(moving.states[-1, VEL] - still.states[-1, VEL]).max() > 0.05   # body velocity differs


def test_a_buoyant_glider_rises_and_floats_at_the_surface():
    """M13: with the displaced mass leaving the water over one hull diameter, a glider 0.25 kg buoyant
    floats with its CB (0.25 / 52) x 0.22 m = 1.06 mm above the surface, and stays there."""
    doc = yaml.safe_load(SCENARIO.read_text())
    doc["initial"].update(position=[0.0, 0.0, 20.0], euler_deg=[0.0, 20.0, 0.0],
                          actuators={"r_px": -0.0103, "mu": 0.0, "m_b": 0.75})
    doc["duration"] = 1200
    scn = parse_scenario(doc, SCENARIO.parent)
    res = run_scenario(scn)
    depth = res.states[:, 2]
    assert depth.min() > -0.22                                   # never leaves the water entirely
    float_depth = -(0.25 / scn.params.vehicle.mbar) * scn.params.vehicle.hull_diameter
    late = res.times > 900
    assert np.abs(depth[late] - float_depth).max() < 2e-4
    assert np.abs(res.states[late][:, VEL]).max() < 0.05        # floating, nearly at rest
