"""`roadprofile plot-calibration CSV`: both lasers' profiles before and after calibration, and the
residuals, from the CSV that roadprofile-calibrate --csv writes."""

from __future__ import annotations

import sys

import numpy as np

from roadprofile.cli_common import HelpFormatter, add_moved, add_version


def add_parser(sub):
    p = sub.add_parser("plot-calibration", help="plot a calibration (profiles before/after, residuals)",
                       description=__doc__, formatter_class=HelpFormatter)
    p.add_argument("csv", help="the CSV from roadprofile-calibrate --csv")
    add_version(p, "roadprofile plot-calibration")
    p.add_argument("-o", "--output", default=None, metavar="PNG", help="the figure (default: CSV name with .png)")
    add_moved(p, "--out", "-o/--output")
    p.add_argument("--window-m", type=float, default=1.5, help="half-width around the bump to show")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    need = ("pass", "kind", "x_m", "height_m")
    try:
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file: said below in one line
            data = np.genfromtxt(args.csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
        if data.dtype.names is None or not set(need) <= set(data.dtype.names) or data.size == 0:
            raise ValueError("not a calibration CSV (roadprofile-calibrate --csv writes one: a header "
                             f"{','.join(need)} and rows)")
        data = np.atleast_1d(data)
    except (OSError, ValueError, IndexError) as exc:
        msg = str(exc) if "calibration CSV" in str(exc) else (exc.strerror if isinstance(exc, OSError) and exc.strerror
                                                              else "not a calibration CSV (empty or unreadable)")
        print(f"roadprofile plot-calibration: error: {args.csv}: {msg}", file=sys.stderr)
        return 2
    passes = sorted(set(int(p) for p in data["pass"]))
    fig, axes = plt.subplots(2, len(passes), figsize=(6 * len(passes), 7), squeeze=False)
    for j, k in enumerate(passes):
        sel = data[data["pass"] == k]
        l1 = sel[sel["kind"] == "laser1"]
        o = np.argsort(l1["x_m"])
        x1, h1 = l1["x_m"][o], l1["height_m"][o]
        bump = x1[np.argmax(h1 - np.median(h1))]
        ax, axr = axes[0, j], axes[1, j]
        ax.plot(x1, 1e3 * h1, "k-", lw=1.5, label="laser 1 (reference)")
        for kind, style, label in (("laser2_before", "r.", "laser 2, nominal geometry"),
                                   ("laser2_after", "b.", "laser 2, calibrated")):
            l2 = sel[sel["kind"] == kind]
            ax.plot(l2["x_m"], 1e3 * l2["height_m"], style, ms=3, label=label)
            res = l2["height_m"] - np.interp(l2["x_m"], x1, h1)
            near = np.abs(l2["x_m"] - bump) < args.window_m
            axr.plot(l2["x_m"][near], 1e3 * res[near], style, ms=3,
                     label=f"{label}: RMS {1e3 * np.sqrt(np.mean(res[near] ** 2)):.2f} mm")
        for a in (ax, axr):
            a.set_xlim(bump - args.window_m, bump + args.window_m)
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
        ax.set_title(f"pass {k + 1}")
        ax.set_ylabel("road height [mm]")
        axr.set_ylabel("laser 2 minus laser 1 [mm]")
        axr.set_xlabel("distance along the path [m]")
    fig.suptitle("Laser calibration: laser 2's profile against laser 1's, before and after")
    fig.tight_layout()
    out = args.output or args.csv.rsplit(".", 1)[0] + ".png"
    from roadprofile.outputs import save_figure
    save_figure(fig, out, dpi=120)
    print(out)
    return 0
