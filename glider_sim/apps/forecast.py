"""``glider-sim forecast LOG... --mission PATH.mi [--cache-dir DIR] [--vehicle V.yaml] [--start TIME] [--hours H]
[--current dac|history|FLOW.yaml] [--bathymetry DEPTH|FILE] [--members N] [--seed S] [--workers N] --out DIR``:
where a deployed glider will surface (docs/forecast.md).

The glider's own mission file flown from its last surface fix at or before ``--start`` by the simulation
(its vehicle file, the water column of the logs' CTD, the sea floor of ``--bathymetry`` or of the logs'
altimeter), in the current ``--current`` names; with ``--members`` an ensemble over the current's
uncertainty, the flight's error measured on the dives before the start and the vehicle's identified
standard errors, run on the machine's cores. Writes summary.json, track.csv, forecast.geojson and
forecast.png into ``--out``.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import textwrap
import time
from pathlib import Path

import numpy as np

from glider_control.missionfile import mission_keys, read
from glider_sim import forecast as fc
from glider_sim.apps.identify import identified
from glider_sim.apps.scenarios import check_scenario, scenario_controller
from glider_sim.apps.sweep import open_executor
from glider_sim.checks import check_output, read_yaml
from glider_sim.errors import ConfigError, NumericalError, OutsideDomain
from glider_sim.flightmodel import ctd_water
from glider_sim.headless import run_scenario
from glider_sim.output import write_json
from glider_sim.scenario import parse_scenario
from glider_sim.share import share_dir
from glider_sim.slocum import SurfaceLog, read_surfacings

STEPS = (0.5, 0.25)      # s, the physics step of a run, and the finer one a run that blew up at it is flown again with
CONTROL_RATE = 0.25      # Hz: a Slocum's flight computer cycle (4 s)
OUTPUT_RATE = 0.1        # Hz of the track
MIN_PROFILE = 5.0        # m of CTD depth range before the start for a water column from the logs
DEFAULT_VEHICLE = "slocum_g2_200m"


def vehicle_of(name: str | None, log: SurfaceLog, say=print) -> Path:
    """The vehicle file: ``--vehicle`` (a path or a shipped name), else the shipped identified file of the
    glider the logs name, else DEFAULT_VEHICLE; said in one line."""
    vehicles = share_dir() / "config" / "vehicles"
    if name is None:
        own = vehicles / f"{log.glider}_identified.yaml"
        path = own if log.glider and own.is_file() else vehicles / f"{DEFAULT_VEHICLE}.yaml"
        say(f"vehicle: {path.name} (" + ("identified on this glider's logs)" if path == own else
            f"no identified file of glider {log.glider!r} shipped: --vehicle sets one)"))
        return path
    path = Path(name) if Path(name).suffix else vehicles / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError("--vehicle", f"{name} is neither a file nor a shipped vehicle "
                          f"({', '.join(sorted(p.stem for p in vehicles.glob('*.yaml')))})")
    return path


def water_of(log: SurfaceLog, start: fc.Start, g: float, say=print):
    """The water column of the logs' CTD before the start (None, said, if it spans less than MIN_PROFILE m)."""
    ctd = log.ctd
    before = None if ctd is None else ctd.t <= start.time
    if ctd is None or before.sum() < 2 or np.ptp(ctd.pressure[before]) < MIN_PROFILE * 1e4:
        say(f"water: the logs hold no CTD profile of {MIN_PROFILE:g} m before the start: the vehicle file's density")
        return None
    say(f"water: the logs' CTD, {before.sum()} samples before the start to {ctd.pressure[before].max() / 1e4:.0f} dbar")
    return ctd_water(ctd.pressure[before], ctd.density[before], ctd.temperature[before], g)


def bathymetry_of(text: str | None, start: fc.Start) -> tuple[dict | None, str]:
    """The sea floor: ``--bathymetry`` (a depth in m; a YAML file holding a mapping as the scenario key
    ``bathymetry`` takes, its files relative to it; a CF NetCDF grid of GEBCO's form: ``elevation``, positive
    up, on latitude/longitude), else the logs' altimeter water depth before the start, else none (the dives
    go to their depth); and that in words."""
    if text is None:
        if start.water_depth is None:
            return None, "no sea floor: neither --bathymetry nor an altimeter water depth in the logs before the start"
        return ({"type": "constant", "depth": start.water_depth},
                f"flat at {start.water_depth:.1f} m (the altimeter's water depth before the start)")
    path = Path(text)
    if path.suffix in (".yaml", ".yml"):
        spec = dict(read_yaml(path, "bathymetry file", "--bathymetry"))
        if "file" in spec:
            spec["file"] = str((path.parent / str(spec["file"])).resolve())
        return spec, f"the file {text}"
    if path.suffix == ".nc":
        return ({"type": "netcdf", "file": str(path.resolve()), "variable": "elevation", "positive": "up"},
                f"the grid {text} (GEBCO's form: elevation, positive up)")
    try:
        depth = float(text)
    except ValueError:
        raise ConfigError("--bathymetry", "must be a depth (m), a bathymetry YAML file or a NetCDF grid", text) from None
    if not 1.0 <= depth <= 11000.0:
        raise ConfigError("--bathymetry", "must be a depth in [1, 11000] m, a bathymetry YAML file or a NetCDF grid",
                          text)
    return {"type": "constant", "depth": depth}, f"flat at {depth:g} m (--bathymetry)"


def current_of(kind: str, log: SurfaceLog, start: fc.Start, hours: float) -> fc.Current:
    """The current ``--current`` names (F2): dac, history, or a flow file (any flow a scenario takes)."""
    if kind == "dac":
        return fc.dac_current(log, start)
    if kind == "history":
        return fc.history_current(log, start, hours)
    if not Path(kind).is_file():
        raise ConfigError("--current", "must be dac, history or a flow file", kind)
    # as a mapping, so that a NetCDF grid is placed about the start (the scenario's origin) as a scenario's is
    return fc.Current(_files_resolved(read_yaml(Path(kind), "flow file", "--current"), Path(kind).parent),
                      np.zeros(2), f"the flow file {kind}")


def _files_resolved(spec, base: Path):
    """A flow spec with its ``file`` entries (its own, its ``flows``') made absolute from ``base``."""
    if not isinstance(spec, dict):
        return spec
    out = {**spec, **({"file": str((base / str(spec["file"])).resolve())} if "file" in spec else {})}
    if isinstance(spec.get("flows"), list):
        out["flows"] = [_files_resolved(f, base) for f in spec["flows"]]
    return out


def waypoint_index(start: fc.Start, mission: dict) -> int:
    """The mission's waypoint the logs say the glider steers to at the start (the nearest to the logged one;
    -1, the mission's own first choice, if the logs do not say or the mission has none)."""
    waypoints = np.reshape(mission.get("waypoints", ()), (-1, 2))
    if start.waypoint is None or not len(waypoints):
        return mission.get("initial_waypoint", -1)
    logged = fc.to_local(start, *start.waypoint)
    return int(np.argmin(np.hypot(*(waypoints - logged).T)))


@dataclasses.dataclass(frozen=True)
class Plan:
    """What every member flies: the scenario (without its flow), the water, the current, the flight's error
    through the water (m/s per component, F3a) and its identified parameters (name -> (value, std))."""
    doc: dict
    water: object
    current: fc.Current
    identified: dict
    flight_std: float = 0.0

    def drift_std(self) -> np.ndarray:
        """m/s per component (north, east): the spread of the current and of the flight through the water."""
        return np.hypot(self.current.std, self.flight_std)


def member_jobs(plan: Plan, members: int, seed: int) -> list[tuple]:
    """The runs: the forecast itself (the nominal current and vehicle), then ``members`` drawn from the
    current's and the flight's spread (a constant offset over the forecast) and the identified parameters' (F3)."""
    rng = np.random.default_rng(seed)
    jobs = [(plan, np.zeros(2), {}, seed)]
    for k in range(members):
        offset = rng.normal(0.0, 1.0, 2) * plan.drift_std()
        values = {n: float(v + s * rng.normal()) for n, (v, s) in sorted(plan.identified.items())}
        jobs.append((plan, offset, values, seed + 1 + k))
    return jobs


def fly(job: tuple) -> dict:
    """One member: its surfacings (the first fix after each dive: t s from the start, north, east m) and track;
    flown at STEPS[0], again at STEPS[1] if it blew up (a stiff vehicle of the ensemble)."""
    from glider_sim.flightmodel import with_parameters
    plan, offset, values, seed = job
    flow = plan.current.flow
    if np.any(offset):
        flow = {"type": "sum", "flows": [flow, {"type": "uniform", "V": [float(offset[0]), float(offset[1]), 0.0]}]}
    for dt in STEPS:
        scn = parse_scenario({**plan.doc, "flow": flow, "seed": seed, "dt": dt}, share_dir() / "config" / "flows")
        if plan.water is not None:
            scn = dataclasses.replace(scn, water=plan.water)
        if values:
            params = with_parameters(scn.params, values)
            scn = dataclasses.replace(scn, params=params, model_params=with_parameters(scn.model_params, values))
        controller = scenario_controller(scn)
        try:
            result = run_scenario(scn, controller, until=lambda: controller.state == "ABORT")
            break
        except OutsideDomain as e:
            return {"error": e.reason}
        except NumericalError as e:
            if dt == STEPS[-1]:
                return {"error": str(e)}
    fixes = [t1 for _, t1, _ in controller.navigator.dead_reckoning.measured]
    k = np.searchsorted(result.times, fixes).clip(0, len(result.times) - 1)
    return {"surfacings": [[float(result.times[i]), *map(float, result.states[i, :2])] for i in k],
            "track": np.column_stack([result.times, result.states[:, :3]]).tolist(),
            "aborted": controller.state == "ABORT", "contacts": len(result.contacts), "dt": dt}


def summary_of(start: fc.Start, runs: list[dict], hindcast: list, plan: Plan, notes: dict) -> dict:
    """summary.json (docs/forecast.md): the start, each forecast surfacing with its time spread and region, the
    hindcast."""
    nominal, members = runs[0], [r for r in runs[1:] if "surfacings" in r]
    surfacings = []
    for k, (t, n, e) in enumerate(nominal["surfacings"]):
        points = np.array([m["surfacings"][k][1:] for m in members if len(m["surfacings"]) > k] or [[n, e]])
        times = np.array([m["surfacings"][k][0] for m in members if len(m["surfacings"]) > k] or [t])
        sigma = None if len(points) > 2 else plan.drift_std() * t    # stated: the spread over the time
        outline, area = fc.region(np.vstack([points, [[n, e]]]) if len(points) > 2 else np.array([[n, e]]),
                                  sigma)
        lat, lon = fc.to_geodetic(start, np.array([n, e]))
        surfacings.append({"time": start.time + t, "latitude": float(lat), "longitude": float(lon),
                           "time_std_s": float(times.std(ddof=1)) if len(times) > 2 else 0.0,
                           "radius_m": float(np.hypot(*(outline - [n, e]).T).max()), "region_area_km2": area / 1e6,
                           "members": int(len(points)) if len(points) > 2 else 0,
                           "region": fc.to_geodetic(start, outline).tolist()})
        for h in hindcast:
            if h["index"] == k:
                real = fc.to_local(start, h["log"]["latitude"], h["log"]["longitude"])
                h.update(forecast={"time": start.time + t, "latitude": float(lat), "longitude": float(lon)},
                         error_m=float(np.hypot(*(real - [n, e]))), time_error_s=float(start.time + t - h["log"]["time"]),
                         inside_region=fc.inside(outline, real))
    scored = [{k: v for k, v in h.items() if k != "index"} for h in hindcast if "forecast" in h]
    return {"start": {"time": start.time, "latitude": start.latitude, "longitude": start.longitude,
                      "waypoint": None if start.waypoint is None else list(start.waypoint),
                      "surfaced_ago_s": start.surfaced_ago, "timer_known": start.timer_known,
                      "current_ned": start.current.tolist()},
            "surfacings": surfacings, **({"hindcast": scored} if hindcast else {}),
            "current": plan.current.note, "members": len(members),
            "members_failed": [r["error"] for r in runs[1:] if "error" in r], **notes}


def write_outputs(out: Path, start: fc.Start, summary: dict, nominal: dict, real: list, waypoints) -> None:
    """track.csv, forecast.geojson (RFC 7946: lon, lat; rings counterclockwise) and forecast.png in ``out``."""
    track = np.array(nominal["track"])
    latlon = fc.to_geodetic(start, track[:, 1:3])
    with open(out / "track.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "latitude", "longitude", "depth", "north", "east"])
        for (t, n, e, d), (lat, lon) in zip(track, latlon):
            w.writerow([f"{start.time + t:.1f}", f"{lat:.7f}", f"{lon:.7f}", f"{d:.2f}", f"{n:.1f}", f"{e:.1f}"])
    features = [{"type": "Feature", "properties": {"name": "forecast track", "start": start.time},
                 "geometry": {"type": "LineString", "coordinates": [[round(lon, 7), round(lat, 7)] for lat, lon in latlon]}}]
    for k, s in enumerate(summary["surfacings"]):
        features.append({"type": "Feature", "properties": {"name": f"surfacing {k + 1}", "time": s["time"],
                                                           "time_iso": fc.iso(s["time"]), "time_std_s": s["time_std_s"]},
                         "geometry": {"type": "Point", "coordinates": [s["longitude"], s["latitude"]]}})
        ring = [[round(lon, 7), round(lat, 7)] for lat, lon in s["region"]]
        x, y = np.array(ring).T
        if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0.0:      # RFC 7946: exterior counterclockwise
            ring.reverse()
        features.append({"type": "Feature", "properties": {"name": f"surfacing {k + 1}: 95 % region",
                                                           "area_km2": s["region_area_km2"]},
                         "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]}})
    (out / "forecast.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": features}) + "\n")
    figure(out / "forecast.png", summary, latlon, real, waypoints)


def figure(path: Path, summary: dict, latlon: np.ndarray, real: list, waypoints) -> None:
    """The map: the track, the surfacings with their regions, the waypoints, the real fixes after the start."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.plot(latlon[:, 1], latlon[:, 0], "-", color="tab:blue", lw=1, label="forecast track")
    for k, s in enumerate(summary["surfacings"]):
        region = np.array(s["region"])
        ax.fill(region[:, 1], region[:, 0], color="tab:blue", alpha=0.15, label="95 % region" if k == 0 else None)
        ax.plot(s["longitude"], s["latitude"], "o", color="tab:blue", label="forecast surfacing" if k == 0 else None)
        ax.annotate(fc.iso(s["time"])[11:16], (s["longitude"], s["latitude"]), textcoords="offset points", xytext=(5, 5))
    start = summary["start"]
    ax.plot(start["longitude"], start["latitude"], "k^", label="start fix " + fc.iso(start["time"])[11:16])
    if real:
        r = np.array(real)
        ax.plot(r[:, 1], r[:, 0], "s", color="tab:red", label="logged surfacings")
    if len(waypoints):
        w = np.array(waypoints)
        ax.plot(w[:, 1], w[:, 0], "x", color="k", ms=9, label="waypoints")
    lat0 = np.radians(start["latitude"])
    ax.set_aspect(1.0 / np.cos(lat0))
    ax.set_xlabel("longitude (deg E)")
    ax.set_ylabel("latitude (deg N)")
    ax.set_title(textwrap.fill(f"forecast from {fc.iso(start['time'])}: {summary['current']}", 100), fontsize=8)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def add_arguments(parser) -> None:
    parser.add_argument("logs", nargs="+", help="the glider's Slocum files (.sbd/.tbd/.dbd/.ebd ..., compressed too)")
    parser.add_argument("--mission", required=True, help="the Slocum mission file (.mi) it flies, mafiles/ beside")
    parser.add_argument("--cache-dir", help="the folder of the logs' cache files (.cac)")
    parser.add_argument("--vehicle", help="a vehicle file or shipped name (default: the glider's identified file "
                                          f"if shipped, else {DEFAULT_VEHICLE})")
    parser.add_argument("--start", help="ISO 8601 UTC: start from the last surface fix at or before it "
                                        "(default: the logs' last fix)")
    parser.add_argument("--hours", type=float, default=12.0, help="hours forecast (default 12)")
    parser.add_argument("--current", default="dac", help="dac (default), history, or a flow file")
    parser.add_argument("--bathymetry", help="the sea floor: a depth (m) or a bathymetry file (as the scenario key)")
    parser.add_argument("--members", type=int, default=0, help="ensemble members besides the forecast (default 0)")
    parser.add_argument("--seed", type=int, default=0, help="the ensemble's random seed")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: the cores)")
    parser.add_argument("--out", required=True, help="the folder for summary.json, track.csv, forecast.geojson, forecast.png")


@dataclasses.dataclass(frozen=True)
class Request:
    """A forecast asked for: the options of ``glider-sim forecast`` (``current`` a kind, a flow file or a
    ``forecast.Current``)."""
    mission: str
    vehicle: str | None = None
    current: object = "dac"
    bathymetry: str | None = None
    hours: float = 12.0
    members: int = 0
    seed: int = 0
    workers: int = 1


def plan_of(req: Request, log: SurfaceLog, start: fc.Start, say=print) -> tuple[Plan, dict, dict]:
    """The plan every member flies (without the flight's error), notes for the summary, and the mission's keys."""
    mission_file = fc.mission_path(req.mission)
    keys, warnings = mission_keys(read(mission_file), (start.latitude, start.longitude))
    vehicle = vehicle_of(req.vehicle, log, say)
    bathymetry, floor = bathymetry_of(req.bathymetry, start)
    current = req.current if isinstance(req.current, fc.Current) else current_of(req.current, log, start, req.hours)
    say(f"current: {current.note}")
    say(f"sea floor: {floor}")
    mission = {"file": str(mission_file.resolve()), "surfaced_ago": start.surfaced_ago,
               "initial_current": start.current.tolist(), "initial_waypoint": waypoint_index(start, keys)}
    doc = {"description": f"forecast from {fc.iso(start.time)}", "vehicle": str(vehicle.resolve()),
           "origin": {"latitude": start.latitude, "longitude": start.longitude},
           "initial": {"latitude": start.latitude, "longitude": start.longitude, "depth": 0.3},
           "actuators": {"mode": "controller"}, "mission": mission, "dt": STEPS[0],
           "duration": math.ceil(req.hours * 3600.0 * OUTPUT_RATE) / OUTPUT_RATE,
           "output_rate": OUTPUT_RATE, "control_rate": CONTROL_RATE}
    if bathymetry is not None:
        doc["bathymetry"] = bathymetry
    scn = check_scenario(parse_scenario({**doc, "flow": {"type": "uniform", "V": [0.0, 0.0, 0.0]}}))
    water = water_of(log, start, scn.params.vehicle.g, say)
    notes = {"vehicle": vehicle.name, "sea_floor": floor,
             "water": "the logs' CTD before the start" if water is not None else "the vehicle file's density",
             "mission": {"file": str(mission_file), "simulated": sorted(keys), "not_simulated": list(warnings)}}
    return Plan(doc, water, current, identified(vehicle.read_text()) if req.members else {}), notes, keys


def past_dive_jobs(req: Request, log: SurfaceLog, start: fc.Start) -> list[tuple]:
    """The runs of the flight's error (F3a): each past dive (``forecast.past_dives``) forecast from its start,
    in its true current, as (its start, its end surfacing, the job; None, and why, if it cannot be flown)."""
    out = []
    for begin, end in fc.past_dives(log, start):
        s0 = fc.start_of(log, begin.t_last)
        past = dataclasses.replace(req, current=fc.true_current(log, end), members=0,
                                   hours=(end.t_first - s0.time) / 3600.0 + 0.5)
        try:
            plan = plan_of(past, log, s0, say=lambda _: None)[0]
        except ConfigError as e:
            out.append((s0, end, None, str(e)))
            continue
        out.append((s0, end, member_jobs(plan, 0, req.seed)[0], None))
    return out


def flight_error(past: list[tuple], runs: list[dict]) -> tuple[float, dict]:
    """The flight's error through the water (F3a) of the past dives' runs: their misses (the first surfacing,
    or where the run was at the real fix's time if it did not surface) over their durations, pooled by
    ``forecast.flight_std``; m/s per component and the summary's ``flight_error``."""
    errors, rows = [], []
    for (s0, end, _, _), r in zip(past, runs):
        duration = end.t_first - s0.time
        row = {"start": s0.time, "real_fix": end.t_first, "timer_known": s0.timer_known}
        if "error" in r:
            row["not_used"] = r["error"]
        else:
            if r["surfacings"]:
                t, n, e = r["surfacings"][0]
            else:                   # not surfaced within the dive and 30 min: where it was at the real fix's time
                track = np.array(r["track"])
                t, n, e = track[min(int(np.searchsorted(track[:, 0], duration)), len(track) - 1), :3]
            miss = np.array([n, e]) - fc.to_local(s0, end.lat_first, end.lon_first)
            errors.append(miss / duration)
            row.update(error_m=float(np.hypot(*miss)), surfaced=bool(r["surfacings"]),
                       time_error_s=float(t - duration) if r["surfacings"] else None)
        rows.append(row)
    std = fc.flight_std(errors)
    note = (f"+- {std:.3f} m/s per component: {len(errors)} dive(s) before the start hindcast in their true current"
            + "".join(f" ({r['error_m']:.0f} m in {(r['real_fix'] - r['start']) / 60:.0f} min)" for r in rows if "error_m" in r)
            + f", and {fc.FLIGHT_STD:g} m/s as {fc.FLIGHT_PRIOR_WEIGHT:g}")
    return std, {"std_ms": std, "note": note, "dives": rows}


def forecast(log: SurfaceLog, start: fc.Start, req: Request, say=print) -> tuple[dict, dict, list, dict]:
    """The forecast from ``start``: first the past dives' runs (the flight's error, F3a), then the forecast's
    own run and its members; summary.json's document, the forecast's own run, the logged surfacings after the
    start within the forecast (the hindcast's), and the mission's keys. ``say`` takes each choice in words."""
    if not 0.1 <= req.hours <= 240.0:
        raise ConfigError("--hours", "must be in [0.1, 240]", req.hours)
    if not 0 <= req.members <= 1000:
        raise ConfigError("--members", "must be in [0, 1000]", req.members)
    if req.workers < 1:
        raise ConfigError("--workers", "must be at least 1", req.workers)
    wall = time.perf_counter()
    plan, notes, keys = plan_of(req, log, start, say)
    past = past_dive_jobs(req, log, start)
    with open_executor("process", min(req.workers, max(req.members + 1, len(past)))) as run:
        flown = iter(run(fly, [job for _, _, job, _ in past if job is not None]))
        std, notes["flight_error"] = flight_error(past, [next(flown) if job is not None else {"error": why}
                                                         for _, _, job, why in past])
        say(f"flight's error: {notes['flight_error']['note']}")
        plan = dataclasses.replace(plan, flight_std=std)
        runs = run(fly, member_jobs(plan, req.members, req.seed))
    if "error" in runs[0]:
        raise ConfigError("forecast", runs[0]["error"])
    real = [s for s in fc.later_surfacings(log, start) if s.t_first <= start.time + req.hours * 3600.0]
    hindcast = [{"index": k, "log": {"time": s.t_first, "latitude": s.lat_first, "longitude": s.lon_first}}
                for k, s in enumerate(real)]
    summary = summary_of(start, runs, hindcast, plan, {**notes, "wall_s": time.perf_counter() - wall})
    return summary, runs[0], real, keys


def main(args) -> int:
    out = check_output("--out", args.out, folder=True)
    log = read_surfacings(args.logs, args.cache_dir)
    start = fc.start_of(log, None if args.start is None else fc.parse_time(args.start))
    print(f"start: {fc.iso(start.time)} at {start.latitude:.5f} N, {start.longitude:.5f} E, "
          f"{start.surfaced_ago:.0f} s since its surfacing began" + ("" if start.timer_known else
          " (the logs begin at that surfacing: its surfacing timer counted from their first record)"))
    req = Request(args.mission, args.vehicle, args.current, args.bathymetry, args.hours, args.members, args.seed,
                  args.workers)
    summary, nominal, real, keys = forecast(log, start, req)
    write_json(out / "summary.json", summary)
    waypoints = fc.to_geodetic(start, np.reshape(keys.get("waypoints", ()), (-1, 2))) if keys.get("waypoints") else []
    write_outputs(out, start, summary, nominal, [(s.lat_first, s.lon_first) for s in real], waypoints)
    for s in summary["surfacings"]:
        print(f"surfacing {fc.iso(s['time'])} at {s['latitude']:.5f} N, {s['longitude']:.5f} E, "
              f"+- {s['time_std_s'] / 60:.1f} min, within {s['radius_m']:.0f} m")
    for h in summary.get("hindcast", []):
        print(f"hindcast: {h['error_m']:.0f} m and {h['time_error_s'] / 60:+.1f} min from the logged fix "
              f"{fc.iso(h['log']['time'])}, {'inside' if h['inside_region'] else 'outside'} the region")
    print(f"-> {out}/summary.json, track.csv, forecast.geojson, forecast.png")
    return 0
