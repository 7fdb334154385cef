"""`roadprofile export LOG`: the road profile of an estimator log on a uniform distance grid, as
CSV, ERD (UMTRI's format, which ProVAL and RoadRuf read) or OpenCRG (for simulators).

Both lasers are fused where they overlap (the mean of those that measured a grid point); a grid
point no laser measured is a gap. A laser measured a grid point when the point lies between two
of its consecutive valid ROAD_PROFILE points at most 0.25 m apart (the IRI's base length); the
height there is the line between them.

Gaps are never filled silently. CSV marks them (valid = 0, empty height). ERD and CRG have no way
to mark one, so they refuse a profile with gaps unless --fill-gaps-m bridges them on straight
lines; each bridged gap is then listed in the file's header (and in CSV those points keep
valid = 0). Every format's header says where the profile comes from: the log, the date, the
tool's version, the speed range.

CRG: one measured wheel track, copied across --crg-width-m (no cross slope is measured), on a
straight reference line; u is the distance along the path (distance_m), z the road height in
metres. Written with pycrg (ASAM's OpenCRG C API) in double precision, with an explicit
$ROAD_CRG_MODS section that leaves the data where they are: without one, OpenCRG's loaders apply
their default modifiers, which move the start of the reference line to x = y = z = 0.
"""

from __future__ import annotations

import datetime
import sys
from dataclasses import dataclass, field

import numpy as np

from roadprofile.cli_common import HelpFormatter, add_version

MAX_BRIDGE_M = 0.25  # consecutive valid samples further apart leave a gap between them
FORMATS = ("csv", "erd", "crg")
# The modifiers written into every CRG file: each one a no-op, so that a loader that applies the
# file's modifiers (as OpenCRG's do by default) keeps u, v and z as written.
CRG_MODS = {"scale_z_grid": 1.0, "refline_offset_x": 0.0, "refline_offset_y": 0.0, "refline_offset_z": 0.0,
            "refline_offset_phi": 0.0}


def add_parser(sub):
    p = sub.add_parser("export", help="the profile on a uniform distance grid, for other tools (CSV, ERD, CRG)",
                       description=__doc__, formatter_class=HelpFormatter)
    add_version(p, "roadprofile export")
    p.add_argument("log", help="an estimator output log (with ROAD_PROFILE)")
    p.add_argument("--format", choices=FORMATS, help="file format (default: from OUTPUT's suffix, else csv)")
    p.add_argument("--spacing-m", type=float, default=0.05, help="grid spacing in metres")
    p.add_argument("--fill-gaps-m", type=float, default=0.0, metavar="L",
                   help="bridge gaps up to L metres long on straight lines, listed in the header "
                        "(default 0: none; ERD and CRG refuse a profile with gaps)")
    p.add_argument("--crg-width-m", type=float, default=1.0, help="width of the CRG road the track is copied across")
    p.add_argument("-o", "--output", metavar="FILE", help="where to write (default: LOG's name with the format's suffix)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)
    return p


@dataclass
class Profile:
    """A fused profile on a uniform grid; height is NaN in a gap, count the lasers per point."""
    grid: np.ndarray
    height: np.ndarray
    count: np.ndarray
    speed_mps: np.ndarray
    spacing_m: float
    kph: tuple[float, float] | None
    bridged: list[tuple[float, float]] = field(default_factory=list)

    def gaps(self) -> list[tuple[float, float]]:
        """(first, last) distance of each run of unmeasured, unbridged grid points."""
        missing = ~np.isfinite(self.height)
        edges = np.flatnonzero(np.diff(np.concatenate(([0], missing.astype(int), [0]))))
        return [(float(self.grid[a]), float(self.grid[b - 1])) for a, b in zip(edges[::2], edges[1::2])]


def fused_profile(log, spacing_m: float) -> Profile:
    """The lasers of a LogArrays fused on a grid of spacing_m."""
    from roadprofile.roughness import laser_tracks
    tracks = [t for t in laser_tracks(log).values() if t[0].size >= 2]
    if not tracks:
        return Profile(*(np.zeros(0),) * 2, np.zeros(0, int), np.zeros(0), spacing_m, None)
    lo, hi = min(x[0] for x, _, _ in tracks), max(x[-1] for x, _, _ in tracks)
    grid = np.arange(np.ceil(lo / spacing_m), np.floor(hi / spacing_m) + 1) * spacing_m
    total, speed = np.zeros(grid.size), np.zeros(grid.size)
    count, with_speed = np.zeros(grid.size, int), np.zeros(grid.size, int)
    for x, h, v in tracks:
        j = np.clip(np.searchsorted(x, grid), 1, x.size - 1)
        near = (x[j] - x[j - 1] <= MAX_BRIDGE_M) & (grid >= x[j - 1]) & (grid <= x[j])
        total[near] += np.interp(grid[near], x, h)
        count[near] += 1
        known = near & np.isfinite(v[j])
        speed[known] += v[j][known]
        with_speed[known] += 1
    height = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    speed = np.where(with_speed > 0, speed / np.maximum(with_speed, 1), np.nan)
    kph = None
    if np.isfinite(speed).any():
        s = speed[np.isfinite(speed)] * 3.6
        kph = (float(np.percentile(s, 1)), float(np.percentile(s, 99)))
    return Profile(grid, height, count, speed, spacing_m, kph)


def bridge_gaps(p: Profile, max_m: float) -> Profile:
    """The profile with every gap up to max_m long filled on the straight line across it (the
    points stay unmeasured: count 0), and those gaps listed in p.bridged."""
    h = p.height.copy()
    bridged = []
    for a, b in p.gaps():
        if b - a + p.spacing_m <= max_m + 1e-9 and a > p.grid[0] and b < p.grid[-1]:
            k = (p.grid >= a - 1e-9) & (p.grid <= b + 1e-9)
            i0, i1 = np.flatnonzero(k)[[0, -1]]
            h[k] = np.interp(p.grid[k], p.grid[[i0 - 1, i1 + 1]], h[[i0 - 1, i1 + 1]])
            bridged.append((a, b))
    return Profile(p.grid, h, p.count, p.speed_mps, p.spacing_m, p.kph, bridged)


def _provenance(path: str, p: Profile) -> list[str]:
    import roadprofile
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    speed = f"{p.kph[0]:.1f}-{p.kph[1]:.1f} km/h (1st-99th percentile)" if p.kph else "unknown"
    lines = [f"road profile from {path}",
             f"written {now} by roadprofile export {roadprofile.__version__}",
             f"grid spacing {p.spacing_m} m from {p.grid[0]:.3f} m; speed {speed}; "
             f"{int((p.count > 0).sum())} of {p.grid.size} points measured"]
    if p.bridged:
        lines.append(f"{len(p.bridged)} gaps bridged on straight lines (not measured), in m: "
                     + ", ".join(f"{a:.2f}-{b:.2f}" for a, b in p.bridged))
    return lines


def to_csv(path: str, p: Profile) -> str:
    lines = [f"# {ln}" for ln in _provenance(path, p)]
    lines += ["# distance_m: along the travelled path from where the estimator started (ROAD_PROFILE's distance_m)",
              "# height_m: road height, the mean of the lasers that measured the point; empty in a gap "
              "(filled only where listed as bridged above)",
              "# lasers: how many lasers measured the point (between two of its valid samples at most "
              f"{MAX_BRIDGE_M} m apart); valid: 1 measured, 0 not",
              "distance_m,height_m,lasers,valid"]
    for x, h, c in zip(p.grid, p.height, p.count):
        lines.append(f"{x:.3f},{'' if not np.isfinite(h) else f'{h:.7f}'},{c},{int(c > 0)}")
    return "\n".join(lines) + "\n"


def to_erd(path: str, p: Profile) -> str:
    """ERD text format: one channel of height in mm at a constant spacing in m. The second line's
    layout (channels, samples, -1, 1, 5, spacing, -1) is that of the LTPP's profile ERD files;
    the distance of the first sample, which ERD does not hold, is in the header's HISTORY."""
    date = datetime.date.today().strftime("%d/%b/%Y")
    lines = ["ERDFILEV2.00",
             f"{1:6d},{p.grid.size:11d},{-1:7d},{1:7d},{5:7d},{p.spacing_m:13.4f},{-1:7d},",
             f"TITLE   roadprofile export of {path}"[:80],
             "SHORTNAMheight",
             "LONGNAMEroad profile height, the lasers fused",
             "UNITSNAMmm",
             "XUNITS  m",
             f"DATE    {date}"]
    lines += [f"HISTORY {ln}" for ln in _provenance(path, p)]
    lines.append("END")
    lines += [f"{h * 1e3:.5f}" for h in p.height]
    return "\n".join(lines) + "\n"


def read_erd(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(distance_m, height_m) of a one-channel text ERD file (the first channel of a multi-channel
    one), its distance from the HISTORY line this tool writes (else from 0)."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().splitlines()
    if not lines or not lines[0].startswith("ERDFILEV2"):
        raise ValueError(f"{path}: not an ERD file (its first line is not ERDFILEV2.00)")
    try:
        fields = [s for s in lines[1].split(",")]
        nchan, nsamp, spacing = int(fields[0]), int(fields[1]), float(fields[5])
        end = next(i for i, ln in enumerate(lines) if ln.strip() == "END")
    except (IndexError, ValueError, StopIteration):
        raise ValueError(f"{path}: an ERD header without its second line's layout or its END line") from None
    units = next((ln[8:16].strip() for ln in lines[:end] if ln.startswith("UNITSNAM")), "mm")
    scale = {"mm": 1e-3, "m": 1.0, "in": 0.0254, "ft": 0.3048}.get(units)
    if scale is None:
        raise ValueError(f"{path}: height unit {units!r} is not mm, m, in or ft")
    start = 0.0
    for ln in lines[:end]:
        if ln.startswith("HISTORY") and " m from " in ln:
            start = float(ln.split(" m from ")[1].split()[0])
    try:
        data = np.array(" ".join(lines[end + 1:]).split(), float).reshape(-1, nchan)
    except ValueError:
        raise ValueError(f"{path}: its data are not {nchan} numbers per line") from None
    if data.shape[0] != nsamp:
        raise ValueError(f"{path}: {data.shape[0]} samples, its header says {nsamp}")
    return start + spacing * np.arange(nsamp), data[:, 0] * scale


def write_crg(out, path: str, p: Profile, width_m: float) -> None:
    pycrg = _pycrg()
    comment = _provenance(path, p) + [
        "one measured wheel track (the lasers fused), copied across the width: no cross slope is measured",
        "u: distance along the travelled path in m (ROAD_PROFILE's distance_m); z: road height in m",
        "the $ROAD_CRG_MODS below are each a no-op: a loader that applies them keeps u, v and z as "
        "written (without them OpenCRG's default modifiers move the reference line's start to x=y=z=0)"]
    import textwrap
    comment = [part for ln in comment for part in textwrap.wrap(ln, 72)]  # CRG's line length
    z = np.column_stack([p.height, p.height])
    pycrg.write(out, z, p.spacing_m, [-width_m / 2, width_m / 2], 0.0, u0=float(p.grid[0]), fmt="KDBI",
                comment=comment, mods=CRG_MODS)


def read_crg(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(u, z along the reference line, v = 0) of an OpenCRG file, through ASAM's C loader with the
    file's modifiers applied."""
    pycrg = _pycrg()
    try:
        with pycrg.DataSet.open(path) as ds:
            g = ds.grid()
            u = np.asarray(g.u, float)
            return u, ds.create_contact_point().uv_to_z_many(u, np.zeros_like(u))
    except pycrg.OpenCRGError as exc:
        raise ValueError(f"{path}: OpenCRG cannot load it ({str(exc).splitlines()[0]})") from None


def _pycrg():
    try:
        import pycrg
    except ImportError:
        raise ValueError("OpenCRG needs the Python package pycrg (pip install pycrg)") from None
    return pycrg


def run(args) -> int:
    from roadprofile.logio import LogError, check_log_file
    from roadprofile.logstream import stream_log
    from roadprofile.outputs import atomic_output, write_output

    def fail(msg):
        print(f"roadprofile export: error: {msg}", file=sys.stderr)
        return 2

    fmt = args.format
    if fmt is None:
        from pathlib import Path
        suffix = Path(args.output).suffix[1:].lower() if args.output else ""
        fmt = suffix if suffix in FORMATS else "csv"
    if not 0.0 < args.spacing_m <= 1.0:
        return fail("--spacing-m must be in (0, 1]")
    if args.fill_gaps_m < 0:
        return fail("--fill-gaps-m must be at least 0")
    if not args.crg_width_m > 0:
        return fail("--crg-width-m must be positive")
    if fmt == "crg":
        try:
            _pycrg()
        except ValueError as exc:
            return fail(str(exc))
    try:
        check_log_file(args.log)
        log = stream_log(args.log, progress=not args.quiet and sys.stderr.isatty())
    except LogError as exc:
        return fail(str(exc))
    p = fused_profile(log, args.spacing_m)
    if p.grid.size < 2:
        return fail(f"{args.log} has no valid ROAD_PROFILE points (replay the sensors' log through "
                    "roadprofile-estimator first)")
    p = bridge_gaps(p, args.fill_gaps_m)
    gaps = p.gaps()
    if gaps and fmt != "csv":
        longest = max(gaps, key=lambda g: g[1] - g[0])
        return fail(f"the profile has {len(gaps)} gaps no laser measured (the longest {longest[0]:.2f}-"
                    f"{longest[1]:.2f} m); {fmt.upper()} cannot mark a gap: pass --fill-gaps-m "
                    f"{longest[1] - longest[0] + args.spacing_m:.2f} to bridge them on straight lines (listed "
                    "in the header), or export CSV, which marks them")
    out = args.output or str(args.log).rsplit(".", 1)[0] + "." + fmt
    if fmt == "csv":
        write_output(out, to_csv(args.log, p))
    elif fmt == "erd":
        write_output(out, to_erd(args.log, p))
    else:
        try:
            with atomic_output(out) as tmp:
                write_crg(str(tmp), args.log, p, args.crg_width_m)
        except ValueError as exc:  # nothing is left under out: atomic_output removed its file
            return fail(f"OpenCRG refused the profile: {exc}")
    measured = int((p.count > 0).sum())
    print(f"{out}: {p.grid.size} points, {measured} measured" + (f", {len(p.bridged)} gaps bridged" if p.bridged else ""))
    return 0
