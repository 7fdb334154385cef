"""`roadprofile report LOG... -o DIR`: one self-contained HTML page of the road's roughness, for a
test report: per log the profile over distance, the IRI per segment as bars against the usual
thresholds, the displacement PSD on log axes over the ISO 8608 class bands, and a summary table.
The figures are also written as PNGs next to the page; the page embeds them, so it can be mailed
or archived alone.

The profile and the figures are of the lasers' fused track (as `roadprofile export` writes it);
the IRI and ISO 8608 figures are those of `roadprofile roughness` (same segments, same band).
"""

from __future__ import annotations

import base64
import datetime
import html
import sys
from pathlib import Path

import numpy as np

from roadprofile.cli_common import HelpFormatter, add_version

# FHWA's condition thresholds for the IRI of a pavement (in/mi 95 and 170, Conditions and
# Performance reports): below the first "good", up to the second "acceptable", above "poor".
IRI_GOOD_M_PER_KM = 1.5
IRI_ACCEPTABLE_M_PER_KM = 2.7


def add_parser(sub):
    p = sub.add_parser("report", help="an HTML report of the road's roughness (profile, IRI, ISO 8608 PSD)",
                       description=__doc__, formatter_class=HelpFormatter)
    add_version(p, "roadprofile report")
    p.add_argument("logs", nargs="+", metavar="LOG", help="estimator output log(s)")
    p.add_argument("-o", "--output", metavar="DIR", help="the report's folder (default: the first LOG's name + '_report')")
    p.add_argument("--segment-m", type=float, default=100.0, help="IRI segment length in metres")
    p.add_argument("--spacing-m", type=float, default=0.05, help="grid spacing of the profile, at most 0.25")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)
    return p


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def profile_figure(name: str, x, h):
    """The fused profile over distance; gaps are not drawn through."""
    from roadprofile.plots import _line
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(11, 3.2))
    xs, hs = _line(x, np.asarray(h) * 1e3)
    ax.plot(xs, hs, lw=0.7, color="tab:blue")
    ax.set_xlabel("distance along the path [m]")
    ax.set_ylabel("road height [mm]")
    ax.set_title(f"Road profile, the lasers fused: {name}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def iri_figure(name: str, tracks: dict):
    """IRI per segment as bars (the fused track, else each laser), with FHWA's thresholds."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(11, 3.4))
    shown = [n for n in ("fused",) if n in tracks] or [n for n in tracks if not n.startswith("true road")]
    shown += [n for n in tracks if n.startswith("true road")]
    width = 1.0 / (len(shown) + 1)
    for k, n in enumerate(shown):
        segs = [s for s in tracks[n]["segments"] if s["iri_m_per_km"] is not None]
        if not segs:
            continue
        length = segs[0]["end_m"] - segs[0]["start_m"]
        mid = np.array([s["start_m"] for s in segs]) + length * (k + 1) * width
        ax.bar(mid, [s["iri_m_per_km"] for s in segs], width=length * width, label=n,
               color="tab:orange" if n == "fused" else None, edgecolor="0.3", linewidth=0.4)
    ax.axhline(IRI_GOOD_M_PER_KM, color="tab:green", ls="--", lw=1, label=f"good < {IRI_GOOD_M_PER_KM} m/km (FHWA)")
    ax.axhline(IRI_ACCEPTABLE_M_PER_KM, color="tab:red", ls="--", lw=1,
               label=f"acceptable <= {IRI_ACCEPTABLE_M_PER_KM} m/km (FHWA)")
    top = max([s["iri_m_per_km"] for n in shown for s in tracks[n]["segments"] if s["iri_m_per_km"] is not None]
              + [IRI_ACCEPTABLE_M_PER_KM])
    ax.set_ylim(0, top * 1.4)  # room for the legend above the bars
    ax.set_xlabel("segment start along the path [m]")
    ax.set_ylabel("IRI [m/km]")
    ax.set_title(f"International Roughness Index (ASTM E1926) per segment: {name}")
    ax.legend(fontsize=8, ncol=2, loc="upper right")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def psd_figure(name: str, tracks: dict):
    """Third-octave displacement PSD of each track on log axes, over ISO 8608's class bands
    (Gd(n0) (n / n0)^-2, each class a factor 4 around its geometric mean), with the w = 2 fit."""
    from roadprofile.roughness import ISO_BAND_CYCLES_PER_M, ISO_CLASS_UPPER_M3, N0_CYCLES_PER_M
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5))
    n = np.geomspace(*ISO_BAND_CYCLES_PER_M, 50)
    lower = 2e-6
    for k, (cls, upper) in enumerate(ISO_CLASS_UPPER_M3.items()):
        top = upper if np.isfinite(upper) else lower * 4
        ax.fill_between(n, lower * (n / N0_CYCLES_PER_M) ** -2, top * (n / N0_CYCLES_PER_M) ** -2,
                        color="0.93" if k % 2 else "0.86", lw=0)
        ax.text(ISO_BAND_CYCLES_PER_M[1] * 0.8, np.sqrt(lower * top) * (ISO_BAND_CYCLES_PER_M[1] * 0.8 / N0_CYCLES_PER_M) ** -2,
                cls, ha="right", va="center", fontsize=9, color="0.35")
        lower = top
        if k >= 5:
            break
    for name_, t in tracks.items():
        iso = t["iso8608"]
        if not iso:
            continue
        b = iso["bands"]
        line, = ax.loglog(b["n_cycles_per_m"], b["gd_m3"], marker=".", lw=1.2,
                          label=f"{name_}: class {iso['class']}, Gd(n0) {iso['gd_n0_m3'] * 1e6:.0f}e-6 m³")
        nb = np.array(b["n_cycles_per_m"])
        ax.loglog(nb, iso["gd_n0_m3"] * (nb / N0_CYCLES_PER_M) ** -2, ls=":", color=line.get_color(), lw=1)
    ax.set_xlim(*ISO_BAND_CYCLES_PER_M)
    ax.set_xlabel("spatial frequency n [cycles/m]")
    ax.set_ylabel("displacement PSD Gd(n) [m³]")
    ax.set_title(f"ISO 8608 (classes A-F shaded; dotted: the w = 2 fit): {name}", fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return fig


def roughness_figures(name: str, tracks: dict, out: Path, pdf: bool = False) -> list[Path]:
    """The IRI and PSD figures of roughness.analyse_tracks's tracks into the folder out."""
    from roadprofile.plots import _close, _save
    written = []
    for fig_name, make in (("iri", iri_figure), ("psd", psd_figure)):
        fig = make(name, tracks)
        written += _save(fig, out, fig_name, pdf)
        _close(fig)
    return written


def _summary_rows(result: dict, kph) -> list[tuple[str, str]]:
    t = result["tracks"].get("fused") or next(iter(result["tracks"].values()))
    segs = [s for s in t["segments"] if s["iri_m_per_km"] is not None]
    rows = [("segments with an IRI", f"{len(segs)} of {len(t['segments'])} "
             f"({t['segments'][0]['end_m'] - t['segments'][0]['start_m']:g} m each)" if t["segments"] else "none")]
    if segs:
        iri = np.array([s["iri_m_per_km"] for s in segs])
        rows.append(("IRI, mean (min-max)", f"{iri.mean():.2f} m/km ({iri.min():.2f}-{iri.max():.2f})"))
        rows.append(("segments good / acceptable / poor (FHWA)",
                     f"{int((iri < IRI_GOOD_M_PER_KM).sum())} / "
                     f"{int(((iri >= IRI_GOOD_M_PER_KM) & (iri <= IRI_ACCEPTABLE_M_PER_KM)).sum())} / "
                     f"{int((iri > IRI_ACCEPTABLE_M_PER_KM).sum())}"))
    iso = t["iso8608"]
    if iso:
        rows.append(("ISO 8608 class", f"{iso['class']} (Gd(n0) {iso['gd_n0_m3'] * 1e6:.1f}e-6 m³ with w = 2; free fit "
                     f"w = {iso['free_waviness']:.2f}; wavelengths {iso['band_m'][0]:.2f}-{iso['band_m'][1]:.1f} m)"))
    if kph:
        rows.append(("speed", f"{kph[0]:.1f}-{kph[1]:.1f} km/h (1st-99th percentile)"))
    return rows


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(alt)}">'


def run(args) -> int:
    from roadprofile.export import fused_profile
    from roadprofile.logio import LogError, check_log_file
    from roadprofile.logstream import stream_log
    from roadprofile.outputs import output_folder, save_figure, write_output
    from roadprofile.roughness import analyse_tracks, log_tracks

    def fail(msg):
        print(f"roadprofile report: error: {msg}", file=sys.stderr)
        return 2

    if not 0.0 < args.spacing_m <= 0.25:
        return fail("--spacing-m must be in (0, 0.25]")
    if not args.segment_m >= 1.0:
        return fail("--segment-m must be at least 1")
    # Read and check every input before anything is written.
    loaded = []
    for path in args.logs:
        try:
            check_log_file(path)
            log = stream_log(path, progress=not args.quiet and sys.stderr.isatty())
            tracks = log_tracks(log, args.spacing_m)
            if not any(not k.startswith("true road") for k in tracks):
                return fail(f"{path}: no ROAD_PROFILE points (replay the sensors' log through "
                            "roadprofile-estimator first)")
            result = analyse_tracks(path, tracks, args.segment_m, args.spacing_m)
        except (LogError, ValueError) as exc:
            return fail(str(exc))
        loaded.append((path, fused_profile(log, args.spacing_m), result))
    out = output_folder(args.output or str(args.logs[0]).rsplit(".", 1)[0] + "_report")
    from roadprofile.plots import _close
    import roadprofile
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             "<title>Road roughness report</title>",
             "<style>body{font-family:sans-serif;max-width:1150px;margin:1em auto;color:#222}"
             "img{max-width:100%;display:block;margin:0.5em 0}table{border-collapse:collapse;margin:0.5em 0}"
             "td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}th{background:#eee}"
             "h2{border-bottom:1px solid #ccc;margin-top:1.5em}.meta{color:#666;font-size:90%}</style>",
             "</head><body>", "<h1>Road roughness report</h1>",
             f'<p class="meta">roadprofile {html.escape(roadprofile.__version__)}, {now}. IRI: ASTM E1926 per '
             f"{args.segment_m:g} m segment (a segment under 90 % measured gets none). ISO 8608: the fit of the "
             "displacement PSD over the wavelengths stated.</p>"]
    written = []
    for k, (path, prof, result) in enumerate(loaded, 1):
        stem = f"{k:02d}_{Path(path).stem}"
        name = Path(path).name
        figs = []
        ok = prof.count > 0
        fig = profile_figure(name, prof.grid, np.where(ok, prof.height, np.nan))
        figs.append(save_figure(fig, out / f"{stem}_profile.png", dpi=110))
        _close(fig)
        for fig_name, make in (("iri", iri_figure), ("psd", psd_figure)):
            fig = make(name, result["tracks"])
            figs.append(save_figure(fig, out / f"{stem}_{fig_name}.png", dpi=110))
            _close(fig)
        written += figs
        rows = [("log", html.escape(str(path))),
                ("road", f"{prof.grid[0]:.1f}-{prof.grid[-1]:.1f} m, {100 * ok.mean():.1f} % measured")]
        rows += [(a, html.escape(b)) for a, b in _summary_rows(result, prof.kph)]
        parts.append(f"<h2>{html.escape(name)}</h2>")
        parts.append("<table>" + "".join(f"<tr><th>{html.escape(a)}</th><td>{b}</td></tr>" for a, b in rows) + "</table>")
        parts += [_img(p, p.stem) for p in figs]
    parts.append("</body></html>")
    page = out / "report.html"
    write_output(page, "\n".join(parts) + "\n")
    for p in written + [page]:
        print(p)
    return 0
