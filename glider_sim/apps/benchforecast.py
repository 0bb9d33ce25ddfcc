"""``glider-sim bench-forecast [LOG...] [--cache-dir DIR] [--mission M.mi] [--bathymetry B] [--members N]
[--speed-members N] [--json FILE]``: the forecast's hindcasts (docs/forecast.md, "Benchmark").

Every logged surfacing followed by another in the logs is a hindcast: the forecast from its last fix against
the next one's first fix, with each current (``dac``, ``history``, ``true``: a uniform flow of the
depth-averaged current the glider reported at the end), an ensemble with ``dac`` and one with the true
current (is the real fix inside its 95 % region, and how large is it), side by side with dead reckoning from
the logged heading and speed (``m_heading``, ``m_speed``: where the logs hold them) with the start's and the
true current. Then the speed: a 12-hour forecast with ``--speed-members`` members. Default: the comet spiral
logs shipped in test/data/comet (two hindcasts, 2019-08-09) on a flat 37.4 m floor, as glidersim flew them;
glidersim's own figures on that case are quoted beside (they are not run here: it is not a dependency).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from glider_sim import forecast as fc
from glider_sim.apps.forecast import Request, forecast
from glider_sim.errors import ConfigError
from glider_sim.output import write_json
from glider_sim.share import share_dir
from glider_sim.slocum import read_sensors, read_surfacings

COMET = share_dir() / "test" / "data" / "comet"
# glidersim on the 15:27-18:18 dive (data/comet of its repository; the and the data's figures), m
GLIDERSIM = {"2019-08-09T15:27:11Z": {"dac": 351.0, "true": 635.0}}


def dead_reckoning(paths, cache_dir, start: fc.Start, end, current: np.ndarray) -> float | None:
    """m between the real fix and dead reckoning from the logged heading and speed underwater plus ``current``
    over the time from the start to the fix; None when the logs lack m_heading or m_speed then."""
    track = read_sensors(paths, cache_dir, ("m_heading", "m_speed", "m_depth"))
    t, heading, speed, depth = track
    window = (t >= start.time) & (t <= end.t_first)
    if window.sum() < 10:
        return None
    t, heading, speed, depth = t[window], heading[window], speed[window], depth[window]
    under = (depth > 1.0).astype(float)
    v = speed * under * np.stack([np.cos(heading), np.sin(heading)])
    moved = np.trapezoid(v, t, axis=1) + current * (end.t_first - start.time)
    real = fc.to_local(start, end.lat_first, end.lon_first)
    return float(np.hypot(*(real - moved)))


def add_arguments(parser) -> None:
    parser.add_argument("logs", nargs="*", help="Slocum files (default: the comet spiral logs of test/data)")
    parser.add_argument("--cache-dir", help="their cache files' folder (default: test/data/comet/cac)")
    parser.add_argument("--mission", help="the mission flown (default: test/data/comet/missions/spiral)")
    parser.add_argument("--bathymetry", default="37.4", help="the sea floor (default 37.4 m, as glidersim's)")
    parser.add_argument("--members", type=int, default=20, help="ensemble members of each hindcast (default 20)")
    parser.add_argument("--speed-members", type=int, default=50, help="members of the 12-hour run (default 50)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--json", help="also write the figures to this JSON file")


def main(args) -> int:
    if not args.logs and not COMET.is_dir():
        raise ConfigError("logs", f"give the Slocum files: the default ones ({COMET}) are in a source checkout only")
    paths = args.logs or sorted(str(p) for p in (COMET / "logs").iterdir())
    cache = args.cache_dir if args.logs else str(COMET / "cac")
    mission = args.mission or str(COMET / "missions" / "spiral" / "missions" / "spiral.mi")
    log = read_surfacings(paths, cache)
    rows = []
    for begin, end in zip(log.surfacings, log.surfacings[1:]):
        start = fc.start_of(log, begin.t_last)
        hours = (end.t_first - start.time) / 3600.0 + 0.5
        row = {"start": fc.iso(start.time), "real_fix": fc.iso(end.t_first), "minutes": (end.t_first - start.time) / 60}
        currents = {"dac": "dac", "history": "history", "true": fc.true_current(log, end)}
        for kind, current in currents.items():
            try:
                summary = forecast(log, start, Request(mission, None, current, args.bathymetry, hours, 0, 0, 1))[0]
                h = summary["hindcast"][0] if summary.get("hindcast") else None
                row[kind] = None if h is None else {"error_m": h["error_m"], "time_error_s": h["time_error_s"]}
            except Exception as e:          # noqa: BLE001 -- a kind that cannot run here is a row that says why
                row[kind] = {"error": str(e)}
        for kind in ("dac", "true"):
            summary = forecast(log, start, Request(mission, None, currents[kind], args.bathymetry, hours, args.members, 1,
                                                   args.workers))[0]
            h = summary["hindcast"][0] if summary.get("hindcast") else None
            row[f"ensemble_{kind}"] = None if h is None else {
                "error_m": h["error_m"], "inside_region": h["inside_region"], "members": summary["members"],
                "area_km2": summary["surfacings"][0]["region_area_km2"], "radius_m": summary["surfacings"][0]["radius_m"],
                "time_std_s": summary["surfacings"][0]["time_std_s"], "flight_error": summary["flight_error"]}
        row["dead_reckoning"] = {kind: dead_reckoning(paths, cache, start, end, v)
                                 for kind, v in (("start_current", start.current),
                                                 ("true_current", np.array(currents["true"].flow["V"][:2])))}
        row["glidersim"] = GLIDERSIM.get(fc.iso(begin.t_last))
        rows.append(row)
    first = fc.start_of(log, log.surfacings[-2].t_last)
    wall = time.perf_counter()
    forecast(log, first, Request(mission, None, "dac", args.bathymetry, 12.0, args.speed_members, 2, args.workers))
    speed = {"hours": 12.0, "members": args.speed_members, "workers": args.workers, "wall_s": time.perf_counter() - wall}
    print(table(rows))
    print(f"a 12-hour forecast with {args.speed_members} members on {args.workers} workers: {speed['wall_s']:.0f} s")
    if args.json:
        write_json(args.json, {"logs": [Path(p).name for p in paths], "hindcasts": rows, "speed": speed})
    return 0


def table(rows: list[dict]) -> str:
    """The hindcasts side by side: the miss (m) and time error (min) of each current, the ensemble, DR."""
    def cell(r):
        if r is None:
            return "-"
        if "error" in r:
            return "n/a"
        return f"{r['error_m']:.0f} m {r['time_error_s'] / 60:+.1f} min"
    lines = []
    for r in rows:
        dr, gs = r["dead_reckoning"], r["glidersim"]
        lines.append(f"{r['start']} -> {r['real_fix']} ({r['minutes']:.0f} min)")
        lines.append(f"  forecast: dac {cell(r['dac'])}, history {cell(r['history'])}, true {cell(r['true'])}")
        for kind in ("dac", "true"):
            if e := r[f"ensemble_{kind}"]:
                lines.append(f"  ensemble ({kind}, {e['members']}): {e['error_m']:.0f} m, "
                             f"{'inside' if e['inside_region'] else 'outside'} its 95 % region of {e['area_km2']:.2f} km2 "
                             f"(radius {e['radius_m']:.0f} m); flight's error {e['flight_error']['note']}")
        lines.append("  dead reckoning (logged heading, speed): " + ", ".join(
            f"{k.replace('_', ' ')} {'n/a (no m_heading)' if v is None else f'{v:.0f} m'}" for k, v in dr.items()))
        if gs:
            lines.append(f"  glidersim (quoted): start current {gs['dac']:.0f} m, true current {gs['true']:.0f} m")
    return "\n".join(lines)
