"""`roadprofile roughness INPUT...`: the International Roughness Index per segment of road.

INPUT is an estimator output log (each laser's ROAD_PROFILE is a track, the lasers fused as
`roadprofile export` fuses them another; a simulated log's true road is one more), a CSV profile
(a header line with distance_m and height_m; rows with valid = 0 are gaps), or an ERD or OpenCRG
file (one track; a CRG's along its reference line). Each
track is put on a uniform grid (--spacing-m) and run through the IRI filter of the C++ core
(ASTM E1926: Sayers' golden car at 80 km/h, the 250 mm moving average, the 11 m start; the same
code as core/roughness/iri.hpp). Per segment: start and end, IRI in m/km, the fraction of the
segment the track measured (the filter runs over a gap on the straight line across it; a
segment less than 90 % measured gets no IRI), and the mean speed. Segments are [k L, (k + 1) L)
of the distance along the path, the same for every track. Many inputs run in parallel.

For the whole of each track: the ISO 8608 fit of its displacement PSD (detrended, Hann-windowed
Welch averages, in third-octave bands): Gd(n0) at n0 = 0.1 cycles/m with the waviness w = 2 and
its class A-H, and the free-w fit. Only over the wavelengths the track is good for, which the
output states: an estimator's laser track from 4 sample spacings (at least 0.35 m) to 20 m (its
accuracy beyond is in docs/accuracy.md), a true road or a CSV profile from 4 grid spacings to a
quarter of its length, within ISO 8608's 0.011-2.83 cycles/m.

JSON (--json): {"inputs": [{"input": PATH, "tracks": {NAME: {"segments": [{"start_m", "end_m",
"iri_m_per_km", "valid_fraction", "mean_speed_kph"}], "iso8608": {"gd_n0_m3", "waviness",
"class", "free_gd_n0_m3", "free_waviness", "band_m", "bands": {"n_cycles_per_m", "gd_m3"}}}}}]}: bands
is the third-octave PSD the fit ran on. CSV (--csv): one row per input, track
and segment.
"""

from __future__ import annotations

import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from roadprofile.cli_common import HelpFormatter, add_version

MIN_VALID_FRACTION = 0.9
N0_CYCLES_PER_M = 0.1
ISO_BAND_CYCLES_PER_M = (0.011, 2.83)
# Class limits of Gd(n0) in m^3 (ISO 8608: each class spans a factor 4 around its mean).
ISO_CLASS_UPPER_M3 = {"A": 32e-6, "B": 128e-6, "C": 512e-6, "D": 2048e-6, "E": 8192e-6, "F": 32768e-6,
                      "G": 131072e-6, "H": float("inf")}


def add_parser(sub):
    p = sub.add_parser("roughness", help="IRI per segment of a profile (estimator log or CSV)",
                       description=__doc__, formatter_class=HelpFormatter)
    add_version(p, "roadprofile roughness")
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="estimator output log(s) or CSV profile(s)")
    p.add_argument("--segment-m", type=float, default=100.0, help="segment length in metres (default 100)")
    p.add_argument("--spacing-m", type=float, default=0.05,
                   help="the grid the profile is resampled to, at most 0.25 (default 0.05)")
    p.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    p.add_argument("--csv", metavar="FILE", help="also write the segments as CSV")
    p.add_argument("-q", "--quiet", action="store_true", help="no table on stdout, no progress bar")
    p.set_defaults(run=run)
    return p


def iso8608(z: np.ndarray, spacing_m: float, band_m: tuple[float, float]) -> dict | None:
    """The ISO 8608 fit of a profile on a uniform grid, over wavelengths band_m (short, long)."""
    from scipy import signal
    lo = max(ISO_BAND_CYCLES_PER_M[0], 1.0 / band_m[1])
    hi = min(ISO_BAND_CYCLES_PER_M[1], 1.0 / band_m[0])
    if not hi > 2 * lo or z.size < 64:
        return None
    # Segments long enough to resolve the band's longest wave twice over.
    nper = int(min(z.size, 2 ** np.ceil(np.log2(2.0 / (lo * spacing_m)))))
    n, g = signal.welch(signal.detrend(z), fs=1.0 / spacing_m, window="hann", nperseg=nper, detrend="linear")
    # Third-octave bands, so that the many short-wave bins do not outweigh the few long ones.
    edges = lo * 2.0 ** (np.arange(0, np.log2(hi / lo) * 3 + 1) / 3.0)
    bn, bg = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        k = (n >= a) & (n < b)
        if k.any():
            bn.append(np.sqrt(a * b))
            bg.append(np.mean(g[k]))
    if len(bn) < 3:
        return None
    ln, lg = np.log(np.array(bn) / N0_CYCLES_PER_M), np.log(np.array(bg))
    gd = float(np.exp(np.mean(lg + 2.0 * ln)))  # w = 2
    slope, intercept = np.polyfit(ln, lg, 1)
    cls = next(c for c, upper in ISO_CLASS_UPPER_M3.items() if gd < upper)
    return dict(gd_n0_m3=gd, waviness=2.0, **{"class": cls}, free_gd_n0_m3=float(np.exp(intercept)),
                free_waviness=float(-slope), band_m=[float(1.0 / hi), float(1.0 / lo)],
                bands={"n_cycles_per_m": [float(a) for a in bn], "gd_m3": [float(a) for a in bg]})


def laser_tracks(log) -> dict:
    """sensor_id -> (distance_m, height_m, speed_mps) of each laser's valid ROAD_PROFILE points of a
    LogArrays, in distance order; the speed between consecutive points (NaN where time stands)."""
    out = {}
    for sid in log.ids:
        p = log.profile[sid]
        v = np.asarray(p["valid"], bool)
        x, h, t = np.asarray(p["distance_m"], float)[v], np.asarray(p["height_m"], float)[v], p["utime"][v]
        o = np.argsort(x, kind="stable")
        x, h, t = x[o], h[o], t[o]
        dt = np.diff(t) * 1e-6
        step = np.full(dt.size, np.nan)
        np.divide(np.diff(x), dt, out=step, where=dt > 0)
        out[sid] = (x, h, np.append(step, step[-1:]) if step.size else np.full(x.size, np.nan))
    return out


def _csv_profile(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(distance_m, height_m) of a CSV profile. Rows with valid = 0 (as `roadprofile export`
    writes a gap) are left out; any other height or distance that is not a number, or a distance
    that does not increase, is an error naming its line."""
    import io
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise ValueError(f"{path}: {exc.strerror or exc}") from None
    # Comment lines (# ..., as `roadprofile export` writes) before the header line.
    numbered = [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]
    try:
        data = np.genfromtxt(io.StringIO("\n".join(ln for _, ln in numbered)), delimiter=",", names=True,
                             dtype=float, invalid_raise=True)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: not a CSV profile ({first})") from None
    names = data.dtype.names or ()
    if "distance_m" not in names or "height_m" not in names or data.size < 2:
        raise ValueError(f"{path}: neither an LCM log, an ERD or CRG file nor a CSV profile with a header "
                         "line naming distance_m and height_m")
    x, h = np.atleast_1d(data["distance_m"]), np.atleast_1d(data["height_m"])
    line = np.array([n for n, _ in numbered[1:]])
    keep = np.ones(x.size, bool)
    if "valid" in names:
        keep = np.atleast_1d(data["valid"]) != 0
    bad = keep & ~(np.isfinite(x) & np.isfinite(h))
    if bad.any():
        raise ValueError(f"{path}: line {line[bad][0]}: distance_m or height_m is not a number (mark a gap "
                         "with a valid column of 0, as roadprofile export does)")
    x, h, line = x[keep], h[keep], line[keep]
    back = np.flatnonzero(np.diff(x) <= 0)
    if back.size:
        k = back[0] + 1
        raise ValueError(f"{path}: line {line[k]}: distance_m {x[k]:g} does not increase (after {x[k - 1]:g}); "
                         "sort the profile by distance")
    return x, h


def tracks_of(path: str, spacing_m: float = 0.05, progress: bool = False) -> dict:
    """name -> (distance_m, height_m, speed_mps or None) of the valid samples, in path order: each
    laser's and the lasers fused (an estimator log), the true road (a simulated log), or the one
    track of a CSV, ERD or OpenCRG profile."""
    from roadprofile.export import read_crg, read_erd
    from roadprofile.logio import LogError, check_log_file
    try:
        with open(path, "rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise ValueError(f"{path}: {exc.strerror or exc}") from None
    if head.startswith(b"ERDFILEV2"):
        x, h = read_erd(path)
        ok = np.isfinite(h)
        return {"profile": (x[ok], h[ok], None)}
    if head.lstrip().startswith(b"$"):
        x, h = read_crg(path)
        return {"profile": (x, h, None)}
    if head[:4] != b"\xed\xa1\xda\x01":
        x, h = _csv_profile(path)
        return {"profile": (x, h, None)}
    check_log_file(path)
    from roadprofile.logstream import stream_log
    try:
        log = stream_log(path, progress=progress)
    except LogError as exc:
        raise ValueError(str(exc)) from None
    out = log_tracks(log, spacing_m)
    if not out:
        raise ValueError(f"{path}: no ROAD_PROFILE points (replay the sensors' log through "
                         "roadprofile-estimator first)")
    return out


def log_tracks(log, spacing_m: float = 0.05) -> dict:
    """The tracks of a LogArrays, as tracks_of gives them."""
    return dict(iter_log_tracks(log, spacing_m))


def iter_log_tracks(log, spacing_m: float = 0.05):
    """(name, track) of a LogArrays one at a time, each made when it is asked for: an hour of log
    is then analysed in the memory of one track."""
    from roadprofile.export import fused_profile
    lasers = laser_tracks(log)
    n_lasers = len(lasers)
    for sid in list(lasers):
        yield sid, lasers.pop(sid)
    del lasers
    if n_lasers > 1:
        fused = fused_profile(log, spacing_m)
        if fused.grid.size >= 2:
            k = fused.count > 0
            track = (fused.grid[k], fused.height[k], fused.speed_mps[k])
            del fused, k
            yield "fused", track
            del track
    if log.truth:
        sid = sorted(log.truth)[0]
        tr = log.truth[sid]
        o = np.argsort(tr["footprint_distance_m"], kind="stable")
        yield f"true road ({sid})", (np.asarray(tr["footprint_distance_m"], float)[o],
                                     np.asarray(tr["road_height_m"], float)[o], None)


def segments_of(x, h, speed, segment_m: float, spacing_m: float, estimated: bool = False):
    """(the IRI of each segment of one track, its ISO 8608 fit or None)."""
    from roadprofile import _core
    if x.size < 2:
        return [], None
    order = np.argsort(x, kind="stable")
    x, h = x[order], h[order]
    speed = speed[order] if speed is not None else None
    grid = np.arange(x[0], x[-1], spacing_m)
    if grid.size < 2:
        return [], None
    z = np.interp(grid, x, h)
    # A grid point is measured when a valid sample lies within the IRI's 250 mm base of it.
    j = np.clip(np.searchsorted(x, grid), 1, x.size - 1)
    near = np.minimum(np.abs(x[j] - grid), np.abs(x[j - 1] - grid)) <= 0.25
    slopes = _core.iri_rectified_slopes(z, spacing_m)  # step i starts at grid[i]
    segs = []
    # Segments on one origin for every track and input: [k L, (k + 1) L) of the path's distance.
    start = np.floor(x[0] / segment_m) * segment_m
    while start < x[-1]:
        end = start + segment_m
        a, b = np.searchsorted(grid, [start, end])
        # Measured fraction of the whole segment: what lies before the track's start or beyond
        # its end counts as not measured.
        valid = float(np.sum(near[a:b]) * spacing_m / segment_m) if b > a else 0.0
        s = slopes[a:min(b, slopes.size)]
        iri = float(np.mean(s) * 1e3) if s.size and valid >= MIN_VALID_FRACTION else None
        kph = None
        if speed is not None:
            k0, k1 = np.searchsorted(x, [start, end])
            part = speed[k0:k1]
            if np.isfinite(part).any():
                kph = float(np.nanmean(part) * 3.6)
        segs.append(dict(start_m=float(start), end_m=float(end), iri_m_per_km=iri, valid_fraction=valid,
                         mean_speed_kph=kph))
        start += segment_m
    length = float(x[-1] - x[0])
    if estimated:
        band = (max(0.35, 4.0 * float(np.median(np.diff(x)))), 20.0)
    else:
        band = (4.0 * spacing_m, min(1.0 / ISO_BAND_CYCLES_PER_M[0], length / 4.0))
    return segs, iso8608(z, spacing_m, band)


def analyse(path: str, segment_m: float, spacing_m: float, progress: bool = False) -> dict:
    return analyse_tracks(path, tracks_of(path, spacing_m, progress), segment_m, spacing_m)


def analyse_tracks(path: str, found, segment_m: float, spacing_m: float) -> dict:
    """{"input", "tracks": {name: {"segments", "iso8608"}}} of tracks_of's tracks (a dict, or
    (name, track) pairs, each of which may go once analysed)."""
    tracks = {}
    longest = 0.0
    for name, (x, h, v) in (found.items() if isinstance(found, dict) else found):
        longest = max(longest, float(x[-1] - x[0]) if x.size else 0.0)
        # The estimator's tracks carry their speed; the true road and a CSV do not.
        segs, iso = segments_of(x, h, v, segment_m, spacing_m, estimated=v is not None)
        tracks[name] = {"segments": segs, "iso8608": iso}
        del x, h, v
    if longest < segment_m:
        raise ValueError(f"{path}: the profile is {longest:.1f} m long, shorter than one segment "
                         f"(--segment-m {segment_m:g})")
    return {"input": path, "tracks": tracks}


def _analyse(args):
    try:
        return analyse(*args)
    except (OSError, ValueError) as exc:
        return {"input": args[0], "error": str(exc)}


def table(results: list[dict]) -> str:
    lines = []
    for r in results:
        lines.append(f"{r['input']}:")
        names = list(r["tracks"])
        lines.append("  " + f"{'segment [m]':>17}  " + "  ".join(f"{n[:22]:>22}" for n in names))
        rows = max((len(t["segments"]) for t in r["tracks"].values()), default=0)
        for i in range(rows):
            first = next(t["segments"][i] for t in r["tracks"].values() if i < len(t["segments"]))
            cells = []
            for n in names:
                s = r["tracks"][n]["segments"]
                v = s[i]["iri_m_per_km"] if i < len(s) else None
                cells.append(f"{'-' if v is None else f'{v:.3f} m/km':>22}")
            lines.append(f"  {first['start_m']:8.1f}-{first['end_m']:8.1f}  " + "  ".join(cells))
        for n in names:
            iso = r["tracks"][n]["iso8608"]
            if iso:
                lines.append(f"  ISO 8608 {n}: class {iso['class']}, Gd(n0) {iso['gd_n0_m3'] * 1e6:.1f}e-6 m^3 (w = 2; "
                             f"free fit w = {iso['free_waviness']:.2f}), wavelengths {iso['band_m'][0]:.2f}-"
                             f"{iso['band_m'][1]:.1f} m")
    return "\n".join(lines)


def to_csv(results: list[dict]) -> str:
    out = ["input,track,start_m,end_m,iri_m_per_km,valid_fraction,mean_speed_kph"]
    for r in results:
        for name, t in r["tracks"].items():
            for s in t["segments"]:
                iri = "" if s["iri_m_per_km"] is None else f"{s['iri_m_per_km']:.4f}"
                kph = "" if s["mean_speed_kph"] is None else f"{s['mean_speed_kph']:.2f}"
                out.append(f"{r['input']},{name},{s['start_m']:.3f},{s['end_m']:.3f},{iri},{s['valid_fraction']:.4f},{kph}")
    return "\n".join(out) + "\n"


def run(args) -> int:
    from roadprofile.outputs import write_output
    if not 0.0 < args.spacing_m <= 0.25:
        print("roadprofile roughness: error: --spacing-m must be in (0, 0.25] (the IRI's moving average "
              "is 0.25 m)", file=sys.stderr)
        return 2
    if not args.segment_m >= 1.0:
        print("roadprofile roughness: error: --segment-m must be at least 1", file=sys.stderr)
        return 2
    show = not args.quiet and sys.stderr.isatty()
    if len(args.inputs) == 1:  # the log's reading has its progress bar
        results = [_analyse((args.inputs[0], args.segment_m, args.spacing_m, show))]
    else:  # one bar over the inputs, analysed in parallel
        from tqdm import tqdm
        jobs = [(p, args.segment_m, args.spacing_m) for p in args.inputs]
        with ProcessPoolExecutor(max_workers=min(len(jobs), os.cpu_count() or 1)) as pool:
            results = list(tqdm(pool.map(_analyse, jobs), total=len(jobs), desc="roughness", unit="input",
                                disable=not show, leave=False))
    bad = [r for r in results if "error" in r]
    for r in bad:
        print(f"roadprofile roughness: error: {r['error']}", file=sys.stderr)
    if bad:
        return 2
    if args.json:
        write_output(args.json, json.dumps({"inputs": results}, indent=1) + "\n")
    if args.csv:
        write_output(args.csv, to_csv(results))
    if not args.quiet:
        print(table(results))
    return 0
