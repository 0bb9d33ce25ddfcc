"""A scenario for the floors above the core, which the core cannot serve (it imports neither
glider_control nor glider_estimation): the scenario checked whole at load, the core's schema
(glider_sim.scenario) plus the blocks of those floors, ``mission:`` (glider_control.mission.MissionConfig)
and ``estimator:`` (glider_estimation.config.EstimatorConfig), checked even by a command that does not
run them, so that a bad key is refused at start-up (exit 2) by every command alike; the controller it
flies (``scenario_controller``); and the ROS parameters it gives each node (``node_parameters``: bringup
and the launch files).
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

from glider_control.controller import Controller
from glider_control.mission import MissionConfig
from glider_control.missionfile import mission_keys, read
from glider_estimation.config import EstimatorConfig
from glider_sim.errors import ConfigError
from glider_sim.scenario import Scenario, load_scenario
from glider_sim.share import share_dir

LOG = logging.getLogger(__name__)


def mission_config(scn: Scenario) -> MissionConfig:
    """The mission of a scenario: its ``mission:`` block with the scenario's control_rate and origin."""
    return MissionConfig.from_mapping({**scn.mission, "control_rate": scn.control_rate, "origin": scn.origin or ()})


def check_scenario(scn: Scenario) -> Scenario:
    """``scn`` if its mission and estimator blocks are valid, else ConfigError naming the key; a Slocum
    mission file's warnings logged, one line each."""
    try:
        config = mission_config(scn)
    except ConfigError as e:
        if e.key != "mission.control_rate":
            raise
        raise e.renamed("control_rate") from None   # a top-level key
    if config.file:
        for line in mission_keys(read(config.file), scn.origin)[1]:
            LOG.warning("%s", line)
    EstimatorConfig.from_file(share_dir() / "config" / "estimator.yaml", scn.estimator or {})
    return scn


def load_checked(path: str | Path) -> Scenario:
    """load_scenario and check_scenario."""
    return check_scenario(load_scenario(path))


def scenario_controller(scn: Scenario) -> Controller | None:
    """The closed-loop controller of a scenario with ``actuators: {mode: controller}`` (it believes the
    nominal vehicle, ``model_params``, and knows where it was deployed: the initial position), else None."""
    if scn.actuator_mode != "controller":
        return None
    return Controller(scn.model_params, mission_config(scn), scn.water, launch_fix=(float(scn.x0[0]), float(scn.x0[1])))


def node_parameters(scn: Scenario, flow: str = "", frame_prefix: str = "") -> dict[str, dict[str, object]]:
    """ROS parameters of the simulator, controller and estimator for a scenario: the simulator reads the
    scenario itself; the other two get the nominal vehicle (``model_params``), the mission (its file as
    ``mission_file``) or the estimator settings, the scenario's origin as their GPS origin, and their
    rates; the controller its TF frames' prefix (a fleet's vehicle's, ``Fleet.frame_prefix``)."""
    nominal = {**scn.model_params.flat(), "water": "" if scn.water_spec is None else json.dumps(scn.water_spec)}
    origin = {} if scn.origin is None else {"gps_origin_lat": scn.origin[0], "gps_origin_lon": scn.origin[1]}
    mission = {k: v for k, v in scn.mission.items() if k != "file"}
    if "file" in scn.mission:
        mission["mission_file"] = scn.mission["file"]
    return {"simulator": {"scenario": str(scn.path), "flow": flow},
            "controller": {**nominal, **mission, **origin, "control_rate": scn.control_rate,
                           **({"frame_prefix": frame_prefix} if frame_prefix else {})},
            "estimator": {**nominal, **(scn.estimator or {}), **origin, "estimator_rate": scn.estimator_rate}}
