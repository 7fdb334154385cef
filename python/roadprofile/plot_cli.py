"""`roadprofile plot LOG`: report figures (and an accuracy summary when the log has truth)."""

from __future__ import annotations

import sys

from roadprofile.cli_common import HelpFormatter, add_moved, add_version


def add_parser(sub):
    p = sub.add_parser("plot", help="plot a log (raw vs compensated, body motion, preview, status, IRI, PSD)",
                       description="Writes PNG figures of a roadprofile log into a folder and, when the log has SIM_TRUTH,\n"
                                   "prints the accuracy summary. With --live, shows the bus live.",
                       formatter_class=HelpFormatter)
    add_version(p, "roadprofile plot")
    p.add_argument("log", nargs="?", help="LCM log file (an estimator output, or a live recording)")
    p.add_argument("-o", "--output", default=None, metavar="PATH",
                   help="the figures' folder (default: LOG's name + '_plots'); with --live, a PNG of the last "
                        "frame, written when the view stops")
    add_moved(p, "--out", "-o/--output")
    add_moved(p, "--save", "-o/--output")
    p.add_argument("--pdf", action="store_true", help="also write PDF figures")
    p.add_argument("--bump-at-m", type=float, default=None, help="score a bump starting here (m)")
    p.add_argument("--bump-length-m", type=float, default=0.35, help="length of that bump (m)")
    p.add_argument("--from-m", type=float, help="only the road from this distance along the path (m)")
    p.add_argument("--to-m", type=float, help="only the road up to this distance along the path (m)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--live", action="store_true", help="live view of the bus instead of a log")
    p.add_argument("--lcm-url", help="LCM URL for --live (default: $LCM_DEFAULT_URL, else estimator.lcm_url of the config)")
    p.add_argument("--window-s", type=float, default=5.0, help="--live: how many seconds to show")
    add_moved(p, "--seconds", "--window-s")
    p.add_argument("--duration-s", type=float, help="--live: stop after this long (default: until closed)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from roadprofile.logio import LogError
    from roadprofile.logstream import stream_log
    if args.live:
        from roadprofile.live_view import run_live
        return run_live(args)
    if not args.log:
        print("roadprofile plot: give a LOG file, or --live", file=sys.stderr)
        return 2
    if args.from_m is not None and args.to_m is not None and args.to_m <= args.from_m:
        print("roadprofile plot: error: --to-m must be beyond --from-m", file=sys.stderr)
        return 2
    try:
        # One pass into arrays (logstream.py): an hour of log in a few hundred MB.
        log = stream_log(args.log, progress=not args.quiet and sys.stderr.isatty(), from_m=args.from_m, to_m=args.to_m)
    except LogError as exc:
        print(f"roadprofile plot: error: {exc}", file=sys.stderr)
        return 2
    if log.damaged_at_byte is not None:
        print(f"roadprofile plot: warning: {args.log} is truncated or damaged at byte {log.damaged_at_byte} of "
              f"{log.size_bytes}; plotting the {sum(log.counts.values())} messages before it", file=sys.stderr)
    if not log.counts:
        print(f"roadprofile plot: error: {args.log} has no roadprofile messages", file=sys.stderr)
        return 2
    if not log.profile and not log.counts.get("ROAD_PROFILE"):
        print(f"roadprofile plot: note: {args.log} has no ROAD_PROFILE: replay it through "
              "build/bin/roadprofile-estimator --replay first for the compensated profile", file=sys.stderr)
    from roadprofile.plots import make_figures, release_memory
    out = args.output or str(args.log).rsplit(".", 1)[0] + "_plots"
    release_memory()  # what reading the log left behind
    paths = make_figures(log, out, pdf=args.pdf)
    if log.profile:
        # The IRI per 100 m and the ISO 8608 PSD, as `roadprofile roughness` and `report` give them.
        from pathlib import Path

        import numpy as np

        from roadprofile.report import roughness_figures
        from roadprofile.roughness import analyse_tracks, iter_log_tracks
        length = max((float(np.nanmax(p["distance_m"]) - np.nanmin(p["distance_m"]))
                      for p in log.profile.values() if p["distance_m"].size), default=0.0)
        try:  # 100 m segments, 10 m on a shorter drive
            result = analyse_tracks(args.log, iter_log_tracks(log), 100.0 if length >= 100.0 else 10.0, 0.05)
        except ValueError as exc:  # less than one segment of road: no roughness figures
            print(f"roadprofile plot: note: no IRI or PSD figure: {exc}", file=sys.stderr)
        else:
            paths += roughness_figures(Path(args.log).name, result["tracks"], Path(out), pdf=args.pdf)
    for p in paths:
        print(p)
    release_memory()
    if log.truth and log.profile:
        from roadprofile.scoring import format_scores, score_arrays
        bump = None if args.bump_at_m is None else (args.bump_at_m, args.bump_at_m + args.bump_length_m)
        print(format_scores(score_arrays(log, bump=bump)))
    elif log.profile:
        print(statistics(log))
    return 0


def statistics(log) -> str:
    """What a log without simulated truth says by itself: per laser the valid fraction and the
    RMS of the raw and compensated heights (20 m high-passed: the compensation removes the body's
    motion, so the second is smaller), and each channel's rate."""
    import numpy as np
    from roadprofile.scoring import highpass_distance
    lines = ["laser     points   valid  raw RMS mm  compensated RMS mm   (20 m high-passed)"]
    for sid in log.ids:
        p = log.profile[sid]
        v = p["valid"]
        rms = []
        for key in ("raw_height_m", "height_m"):
            if v.sum() > 10:
                _, hp = highpass_distance(p["distance_m"][v], p[key][v])
                rms.append(float(np.sqrt(np.mean(hp ** 2))) * 1e3)
            else:
                rms.append(float("nan"))
        lines.append(f"{sid:8s} {v.size:7d} {100 * v.mean():6.1f}%  {rms[0]:10.2f}  {rms[1]:18.2f}")
    rates = [f"{ch} {r:.1f} Hz" for ch in sorted(log.counts) if (r := log.rate_hz(ch)) is not None]
    lines.append("rates (data time): " + ", ".join(rates))
    return "\n".join(lines)
