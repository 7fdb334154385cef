"""`roadprofile export LOG`: the road profile of an estimator log on a uniform distance grid, as CSV.

Both lasers are fused where they overlap (the mean of those that measured a grid point); a grid
point no laser measured is a gap, marked with valid = 0 and an empty height, never filled in.
A laser measured a grid point when the point lies between two of its consecutive valid
ROAD_PROFILE points at most 0.25 m apart (the IRI's base length); the height there is the line
between them. The header says what the columns are, their units, and where the profile
comes from (the log, the date, the tool's version, the speed range).
"""

from __future__ import annotations

import datetime
import sys

import numpy as np

from roadprofile.cli_common import HelpFormatter, add_version

MAX_BRIDGE_M = 0.25  # consecutive valid samples further apart leave a gap between them


def add_parser(sub):
    p = sub.add_parser("export", help="the profile on a uniform distance grid, for other tools (CSV)",
                       description=__doc__, formatter_class=HelpFormatter)
    add_version(p, "roadprofile export")
    p.add_argument("log", help="an estimator output log (with ROAD_PROFILE)")
    p.add_argument("--format", choices=("csv",), default="csv", help="file format (default csv)")
    p.add_argument("--spacing-m", type=float, default=0.05, help="grid spacing in metres (default 0.05)")
    p.add_argument("-o", "--output", metavar="FILE", help="where to write (default: LOG's name with .csv)")
    p.set_defaults(run=run)
    return p


def fused_profile(log, spacing_m: float):
    """(grid_m, height_m with NaN in gaps, lasers per point, speed range km/h) of a LogArrays."""
    from roadprofile.roughness import laser_tracks
    lasers = [t for t in laser_tracks(log).values() if t[0].size >= 2]
    tracks = [(x, h) for x, h, _ in lasers]
    speeds = [v[np.isfinite(v)] for _, _, v in lasers]
    if not tracks:
        return np.zeros(0), np.zeros(0), np.zeros(0, int), None
    lo, hi = min(x[0] for x, _ in tracks), max(x[-1] for x, _ in tracks)
    grid = np.arange(np.ceil(lo / spacing_m), np.floor(hi / spacing_m) + 1) * spacing_m
    total = np.zeros(grid.size)
    count = np.zeros(grid.size, int)
    for x, h in tracks:
        j = np.clip(np.searchsorted(x, grid), 1, x.size - 1)
        near = (x[j] - x[j - 1] <= MAX_BRIDGE_M) & (grid >= x[j - 1]) & (grid <= x[j])
        total[near] += np.interp(grid[near], x, h)
        count[near] += 1
    height = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    kph = None
    if any(v.size for v in speeds):
        s = np.concatenate(speeds) * 3.6
        kph = (float(np.percentile(s, 1)), float(np.percentile(s, 99)))
    return grid, height, count, kph


def to_csv(path: str, grid, height, count, kph, spacing_m: float) -> str:
    import roadprofile
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    speed = f"{kph[0]:.1f}-{kph[1]:.1f} km/h (1st-99th percentile)" if kph else "unknown"
    lines = [f"# road profile from {path}",
             f"# written {now} by roadprofile export {roadprofile.__version__}",
             f"# grid spacing {spacing_m} m; speed {speed}; {int((count > 0).sum())} of {grid.size} points measured",
             "# distance_m: along the travelled path from where the estimator started (ROAD_PROFILE's distance_m)",
             "# height_m: road height, the mean of the lasers that measured the point; empty in a gap",
             "# lasers: how many lasers measured the point (between two of its valid samples at most "
             f"{MAX_BRIDGE_M} m apart); valid: 1 measured, 0 a gap (not filled in)",
             "distance_m,height_m,lasers,valid"]
    for x, h, c in zip(grid, height, count):
        lines.append(f"{x:.3f},{'' if c == 0 else f'{h:.6f}'},{c},{int(c > 0)}")
    return "\n".join(lines) + "\n"


def run(args) -> int:
    from roadprofile.logio import LogError, check_log_file
    from roadprofile.logstream import stream_log
    from roadprofile.outputs import write_output
    if not 0.0 < args.spacing_m <= 1.0:
        print("roadprofile export: error: --spacing-m must be in (0, 1]", file=sys.stderr)
        return 2
    try:
        check_log_file(args.log)
        log = stream_log(args.log)
    except LogError as exc:
        print(f"roadprofile export: error: {exc}", file=sys.stderr)
        return 2
    grid, height, count, kph = fused_profile(log, args.spacing_m)
    if grid.size == 0:
        print(f"roadprofile export: error: {args.log} has no valid ROAD_PROFILE points (replay the sensors' "
              "log through roadprofile-estimator first)", file=sys.stderr)
        return 2
    out = args.output or str(args.log).rsplit(".", 1)[0] + ".csv"
    write_output(out, to_csv(args.log, grid, height, count, kph, args.spacing_m))
    print(f"{out}: {grid.size} points, {int((count > 0).sum())} measured")
    return 0
