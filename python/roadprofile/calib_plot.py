"""`roadprofile plot-calibration CSV`: both lasers' profiles before and after calibration, and the
residuals, from the CSV that roadprofile-calibrate --csv writes; with `--imu --csv`, what the
IMU's mounting pitch was fitted to; with `--vehicle --csv`, the outputs the car's model was fitted
to (measured, with the config's model and with the fitted one)."""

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
    imu = ("log", "t_s", "imu_x_mps2", "z_less_corners_mps2", "offsets_difference_mps2", "pitch_rad")
    try:
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file: said below in one line
            data = np.genfromtxt(args.csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
        names = set(data.dtype.names or ())
        vehicle = "t_s" in names and any(n.endswith("_measured") for n in names)
        if data.size == 0 or not (set(need) <= names or set(imu) <= names or vehicle):
            raise ValueError("not a calibration CSV (roadprofile-calibrate --csv writes one: a header "
                             f"{','.join(need)}, or with --imu {','.join(imu)}, or with --vehicle t_s and each "
                             "output's _measured, _config and _fitted columns, and rows)")
        data = np.atleast_1d(data)
    except (OSError, ValueError, IndexError) as exc:
        msg = str(exc) if "calibration CSV" in str(exc) else (exc.strerror if isinstance(exc, OSError) and exc.strerror
                                                              else "not a calibration CSV (empty or unreadable)")
        print(f"roadprofile plot-calibration: error: {args.csv}: {msg}", file=sys.stderr)
        return 2
    if set(imu) <= set(data.dtype.names):
        return _plot_imu(args, data, plt)
    if vehicle:
        return _plot_vehicle(args, data, plt)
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
    return _save(fig, args)


def _plot_imu(args, data, plt) -> int:
    """The IMU's z axis less the corners against its x axis: the slope is the mount's pitch."""
    m = float(data["pitch_rad"][0])
    y = data["z_less_corners_mps2"] - data["offsets_difference_mps2"]
    fig, (ax_t, ax_s) = plt.subplots(2, 1, figsize=(10, 8))
    for k in sorted(set(int(v) for v in data["log"])):
        sel = data["log"] == k
        ax_t.plot(data["t_s"][sel], data["imu_x_mps2"][sel], "-", lw=1, label=f"log {k + 1}: IMU x axis")
        ax_t.plot(data["t_s"][sel], 100.0 * y[sel], ".", ms=2,
                  label=f"log {k + 1}: z axis less the corners, less the offsets' drift, times 100")
    ax_t.set_xlabel("time from the log's start [s]")
    ax_t.set_ylabel("[m/s^2]")
    ax_t.grid(alpha=0.3)
    ax_t.legend(fontsize=8)
    ax_s.plot(data["imu_x_mps2"], 1e3 * y, ".", ms=3, alpha=0.6, label="readings (0.1 s means)")
    xs = np.linspace(float(np.min(data["imu_x_mps2"])), float(np.max(data["imu_x_mps2"])), 2)
    ax_s.plot(xs, 1e3 * m * xs, "r-", lw=2, label=f"fit: slope = mount pitch {np.degrees(m):.3f} deg")
    ax_s.set_xlabel("IMU x axis [m/s^2]")
    ax_s.set_ylabel("z less corners, less drift [mm/s^2]")
    ax_s.grid(alpha=0.3)
    ax_s.legend(fontsize=8)
    fig.suptitle("IMU mounting pitch: its z axis reads m times the longitudinal specific force")
    return _save(fig, args)


def _plot_vehicle(args, data, plt) -> int:
    """Each output over the first seconds compared: measured, the config's model, the fitted one."""
    outputs = [n[:-len("_measured")] for n in data.dtype.names if n.endswith("_measured")]
    fig, axes = plt.subplots(len(outputs), 1, figsize=(11, 2.2 * len(outputs)), sharex=True, squeeze=False)
    t = data["t_s"]
    for ax, name in zip(axes[:, 0], outputs):
        meas = data[name + "_measured"]
        for col, style, label in (("_measured", "k-", "measured"), ("_config", "r-", "the config's model"),
                                  ("_fitted", "b-", "the fitted model")):
            y = data[name + col]
            rms = "" if col == "_measured" else f": residual RMS {np.sqrt(np.mean((y - meas) ** 2)):.3g}"
            ax.plot(t, y, style, lw=0.8 if col == "_measured" else 1.0, label=label + rms)
        unit = "rad/s" if name.endswith("_radps") else "m/s^2"
        ax.set_ylabel(f"{name.rsplit('_', 1)[0].replace('_', ' ')}\n[{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time from the log's start [s]")
    fig.suptitle("The car's model: the outputs it was fitted to (low-passed at 20 Hz, means removed)")
    return _save(fig, args)


def _save(fig, args) -> int:
    fig.tight_layout()
    out = args.output or args.csv.rsplit(".", 1)[0] + ".png"
    from roadprofile.outputs import save_figure
    save_figure(fig, out, dpi=120)
    print(out)
    return 0
