"""Fleet files: several gliders in one flow, one clock, one time grid (docs/ros.md, "Fleets").

A fleet file is a scenario file (glider_sim.scenario) with a ``vehicles:`` list. Its other keys are
shared: the flow (and water column), the time grid (``duration``, ``dt`` and the rates), the actuator
mode, the estimator settings, and the defaults of what a vehicle may set. Each entry of ``vehicles``:

    namespace: /glider1             # required: a ROS namespace, unique, none inside another
    vehicle: config/glider.yaml     # a vehicle file, or an inline mapping of vehicle parameters
                                    # (applied over the fleet's vehicle file and vehicle_overrides)
    vehicle_overrides: {...}        # as in a scenario (replaces the fleet's)
    truth_overrides: {...}          # as in a scenario (replaces the fleet's)
    initial: {...}                  # as in a scenario (replaces the fleet's)
    mission: {...}                  # merged over the fleet's mission, key by key
    seed: 1                         # sensor noise (default: the fleet's)

Each vehicle becomes a full Scenario (``parse_scenario`` of the fleet's keys with the entry's), and
every vehicle shares the one flow object of the fleet. Errors name the key: ``vehicles[1].initial.position:
...``, ``vehicles[2].namespace: ...``, one line. A file without ``vehicles`` is a fleet of one, under
``DEFAULT_NAMESPACE``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Mapping

from .checks import read_yaml
from .errors import ConfigError
from .scenario import Scenario, check_duration, parse_scenario, resolve_scenario

DEFAULT_NAMESPACE = "/glider"
MAX_VEHICLES = 64
VEHICLE_KEYS = ("namespace", "vehicle", "vehicle_overrides", "truth_overrides", "initial", "mission", "seed")
# what all vehicles share: the Scenario fields of the environment, taken from the fleet-level scenario
SHARED_FIELDS = ("flow", "water", "flow_spec")
_NAMESPACE = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")
# characters of a namespace: ROS allows 245; 45 are left for the node, topic and service names below it
# (/NS/estimator/describe_parameters), as a ROS name may not exceed 247
MAX_NAMESPACE_LENGTH = 200


@dataclass(frozen=True)
class FleetVehicle:
    """One glider of a fleet: its ROS namespace and its scenario (the fleet's flow and time grid)."""

    namespace: str
    scenario: Scenario


@dataclass(frozen=True, eq=False)
class Fleet:
    """A validated fleet: the vehicles in file order, all on one time grid and one flow."""

    path: Path | None
    vehicles: tuple[FleetVehicle, ...]

    @property
    def duration(self) -> float:
        return self.vehicles[0].scenario.duration

    def frame_prefix(self, vehicle: FleetVehicle) -> str:
        """The prefix of a vehicle's TF frames: its namespace (``glider1/``) in a fleet of several, none alone."""
        return vehicle.namespace.strip("/") + "/" if len(self.vehicles) > 1 else ""

    @property
    def dt(self) -> float:
        return self.vehicles[0].scenario.dt


def parse_fleet(doc: Any, base: Path | None = None, path: Path | None = None) -> Fleet:
    """Validate a fleet mapping (a scenario mapping with ``vehicles``); files relative to ``base``."""
    if not isinstance(doc, Mapping) or "vehicles" not in doc:
        return Fleet(path, (FleetVehicle(DEFAULT_NAMESPACE, parse_scenario(doc, base, path)),))
    shared = {k: v for k, v in doc.items() if k != "vehicles"}
    fleet_scn = parse_scenario(shared, base, path)
    entries = doc["vehicles"]
    if not isinstance(entries, list) or not 1 <= len(entries) <= MAX_VEHICLES:
        raise ConfigError("vehicles", f"must be a list of 1 to {MAX_VEHICLES} vehicles "
                          "({namespace: /glider1, ...})", entries)
    vehicles: list[FleetVehicle] = []
    for i, entry in enumerate(entries):
        name = f"vehicles[{i}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(name, "must be a mapping with a namespace", entry)
        unknown = sorted(set(entry) - set(VEHICLE_KEYS))
        if unknown:
            raise ConfigError(f"{name}.{unknown[0]}", f"unknown key (allowed: {', '.join(VEHICLE_KEYS)}; the flow, "
                              "the time grid and the actuator mode are the fleet's)")
        namespace = _namespace(f"{name}.namespace", entry.get("namespace"), [v.namespace for v in vehicles])
        scn = _vehicle_scenario(name, shared, entry, base, path)
        environment = {f.name: getattr(fleet_scn, f.name) for f in fields(fleet_scn) if f.name in SHARED_FIELDS}
        vehicles.append(FleetVehicle(namespace, replace(scn, **environment)))
    return Fleet(path, tuple(vehicles))


def _namespace(name: str, value: Any, taken: list[str]) -> str:
    """A fully qualified ROS namespace, not taken and not inside (or around) a taken one."""
    if not isinstance(value, str) or not _NAMESPACE.fullmatch(value):
        raise ConfigError(name, "must be a ROS namespace: '/' then names of ASCII letters, digits and '_' (not "
                          f"starting with a digit), separated by '/', e.g. /glider1 or /fleet/glider1; got {value!r}")
    if len(value) > MAX_NAMESPACE_LENGTH:
        raise ConfigError(name, f"must be at most {MAX_NAMESPACE_LENGTH} characters (ROS names are bounded), got "
                          f"{len(value)}: {value[:40]}...")
    for other in taken:
        if value == other or value.startswith(other + "/") or other.startswith(value + "/"):
            raise ConfigError(name, f"{value} is {'taken' if value == other else 'nested with ' + other}: each "
                              "vehicle needs a namespace of its own, none inside another")
    return value


def _vehicle_scenario(name: str, shared: Mapping[str, Any], entry: Mapping[str, Any], base: Path | None,
                      path: Path | None) -> Scenario:
    """The scenario of one vehicle entry: the fleet's keys, the entry's over them; an error in a key the
    entry gave is named ``vehicles[i].KEY``."""
    doc = dict(shared)
    given = {}                                 # the scenario key -> how the entry names it
    for key in ("vehicle_overrides", "truth_overrides", "initial", "seed"):
        if key in entry:
            doc[key], given[key] = entry[key], key
    if "mission" in entry:
        mission = entry["mission"]
        if not isinstance(mission, Mapping):
            raise ConfigError(f"{name}.mission", "must be a mapping", mission)
        doc["mission"], given["mission"] = {**(shared.get("mission") or {}), **mission}, "mission"
    vehicle = entry.get("vehicle")
    if isinstance(vehicle, Mapping):           # an inline block over the fleet's vehicle and overrides
        doc["vehicle_overrides"] = {**(doc.get("vehicle_overrides") or {}), **vehicle}
        given["vehicle_overrides"] = "vehicle"
    elif vehicle is not None:
        doc["vehicle"], given["vehicle"] = vehicle, "vehicle"
    try:
        return parse_scenario(doc, base, path)
    except ConfigError as e:
        top, _, rest = e.key.partition(".")
        if top not in given:
            raise
        top = given[top]
        raise e.renamed(f"{name}.{top}" + (f".{rest}" if rest else "")) from None


def load_fleet(path: str | Path, field: str = "scenario") -> Fleet:
    """Read and validate a fleet (or scenario) file, found as ``load_scenario`` finds one."""
    path = resolve_scenario(path, field)
    return parse_fleet(read_yaml(path, "scenario"), path.parent, path)


def with_duration(fleet: Fleet, duration: Any, name: str = "--duration") -> Fleet:
    """The fleet run for ``duration`` s instead, checked as a scenario's is."""
    first = fleet.vehicles[0].scenario
    duration = check_duration(name, duration, first.dt, first.output_rate)
    return replace(fleet, vehicles=tuple(replace(v, scenario=replace(v.scenario, duration=duration))
                                         for v in fleet.vehicles))
