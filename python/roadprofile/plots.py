"""Figures of a roadprofile log, for a test-day report: one PNG (and optionally PDF) per figure.

Gaps and invalid stretches are not drawn through: invalid samples become NaN (matplotlib breaks
the line there) and are shaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadprofile.logstream import LogArrays
from roadprofile.outputs import output_folder, save_figure


def _masked(values, valid, scale: float = 1.0):
    """values * scale with NaN where not valid, in the values' own precision (heights are 32-bit:
    an hour of them in 64 bits would be tens of MB per copy)."""
    values = np.asarray(values)
    out = np.multiply(values, scale, dtype=values.dtype if values.dtype == np.float32 else np.float64)
    out[~np.asarray(valid, bool)] = np.nan
    return out


def _line(x, y, n: int = 8000):
    """(x, y) thinned for a figure a few thousand pixels wide: per bin of consecutive samples its
    lowest and highest point, in order, so that a spike still shows. Gaps (NaN) stay gaps."""
    x, y = np.asarray(x, float), np.asarray(y)
    if y.dtype not in (np.float32, np.float64):
        y = y.astype(float)
    if x.size <= 2 * n:
        return x, y
    edges = np.linspace(0, x.size, n + 1).astype(int)
    xs, ys = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        if np.isnan(seg).all():
            xs += [x[a]]
            ys += [np.nan]
            continue
        i, j = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        for k in sorted({i, j}):
            xs.append(x[k])
            ys.append(y[k])
        if np.isnan(seg).any():
            xs.append(x[b - 1])
            ys.append(np.nan)
    return np.array(xs), np.array(ys)


def _error_line(p: dict, tr: dict):
    """The thinned line of a laser's error against the truth, 20 m high-passed, in mm (its
    temporaries, the length of the drive, go when it returns)."""
    from roadprofile.scoring import highpass_distance, match_truth
    ok, ti = match_truth(p, tr)
    foot = tr["footprint_distance_m"][ti]
    # A figure shows a few thousand points: a long drive's error is high-passed on a grid of at
    # most 250,000 (2 cm up to 5 km of road).
    span = float(foot.max() - foot.min()) if foot.size else 0.0
    g, hp = highpass_distance(foot, p["height_m"][ok] - tr["road_height_m"][ti], spacing_m=max(0.02, span / 250_000))
    return _line(g, 1e3 * hp)


def _shade_invalid(ax, x, valid, label="invalid / no data"):
    """Shade the stretches of x where valid is False."""
    valid = np.asarray(valid, bool)
    if valid.all() or x.size == 0:
        return
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (~valid).astype(int), [0]])))
    first = True
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(x[a], x[min(b, x.size - 1)], color="0.85", zorder=0, label=label if first else None)
        first = False


def release_memory() -> None:
    """Frees what is no longer used, now: a figure's artists hold reference cycles, so without a
    collection its arrays (tens of MB for an hour of log) would wait for the next one; and glibc
    keeps freed heap pages, which the next figure's temporaries would then add to. Between the
    stages of a long plot this keeps the peak at one stage's temporaries."""
    import ctypes
    import gc
    gc.collect()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc: its allocator returns memory its own way
        pass


def _close(fig) -> None:
    import matplotlib.pyplot as plt
    plt.close(fig)
    release_memory()


def _save(fig, out: Path, name: str, pdf: bool) -> list[Path]:
    fig.tight_layout()
    paths = [save_figure(fig, out / f"{name}.png", dpi=130)]
    if pdf:
        paths.append(save_figure(fig, out / f"{name}.pdf"))
    return paths


def make_figures(log: LogArrays, out_dir: str, pdf: bool = False) -> list[Path]:
    """The report's figures of a log read by logstream.stream_log."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = output_folder(out_dir)
    written: list[Path] = []
    ids = log.ids
    have_truth = bool(log.truth)
    t0 = log.first_input_utime
    if t0 is None:
        t0 = min((int(p["utime"][0]) for p in log.profile.values() if p["utime"].size), default=0)

    # 1. Raw vs compensated over time (the paper's Fig. 5, 8, 9), truth if known.
    if ids:
        fig, axes = plt.subplots(len(ids), 1, figsize=(11, 3.6 * len(ids)), sharex=True, squeeze=False)
        for ax, sid in zip(axes[:, 0], ids):
            p = log.profile[sid]
            t = (p["utime"] - t0) / 1e6
            ax.plot(*_line(t, _masked(p["raw_height_m"], p["valid"], 1e3)), color="tab:red", lw=1, label="raw (uncompensated)")
            ax.plot(*_line(t, _masked(p["height_m"], p["valid"], 1e3)), color="tab:blue", lw=1.2, label="compensated")
            if sid in log.truth:
                tr = log.truth[sid]
                ax.plot(*_line((tr["utime"] - t0) / 1e6, 1e3 * tr["road_height_m"]), "k--", lw=0.8, label="true road")
            _shade_invalid(ax, t, p["valid"])
            ax.set_ylabel(f"{sid} road height [mm]")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        axes[0, 0].set_title("Road height from the lasers: raw signal and compensated for body heave and pitch")
        written += _save(fig, out, "profile_vs_time", pdf)
        _close(fig)

        # 2. Over distance, with the error against truth.
        rows = 2 if have_truth else 1
        fig, axes = plt.subplots(rows, 1, figsize=(11, 3.8 * rows), sharex=True, squeeze=False)
        for sid in ids:
            p = log.profile[sid]
            axes[0, 0].plot(*_line(p["distance_m"], _masked(p["height_m"], p["valid"], 1e3)), lw=1, label=f"{sid} compensated")
            if sid in log.truth:
                axes[1, 0].plot(*_error_line(p, log.truth[sid]), lw=0.8, label=f"{sid} error (20 m high-passed)")
        if have_truth:
            x, z = log.truth_road(first_laser_only=True)
            axes[0, 0].plot(*_line(x, 1e3 * z), "k--", lw=0.8, label="true road")
            axes[1, 0].set_ylabel("error [mm]")
            axes[1, 0].grid(alpha=0.3)
            axes[1, 0].legend(fontsize=8)
        axes[0, 0].set_ylabel("road height [mm]")
        axes[0, 0].grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[-1, 0].set_xlabel("distance along the path [m]")
        axes[0, 0].set_title("Road profile over distance")
        written += _save(fig, out, "profile_vs_distance", pdf)
        _close(fig)

        # 3. Body heave and pitch estimates (the paper's Fig. 7).
        p = log.profile[ids[0]]
        t = (p["utime"] - t0) / 1e6
        fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
        axes[0].plot(*_line(t, _masked(p["heave_m"], p["valid"], 1e3)), label="estimated")
        axes[1].plot(*_line(t, _masked(p["pitch_rad"], p["valid"], 1e3)), label="estimated")
        if ids[0] in log.truth:
            tr = log.truth[ids[0]]
            tt = (tr["utime"] - t0) / 1e6
            axes[0].plot(*_line(tt, 1e3 * tr["heave_m"]), "k--", lw=0.8, label="true")
            axes[1].plot(*_line(tt, 1e3 * tr["pitch_rad"]), "k--", lw=0.8, label="true")
        axes[0].set_ylabel("body heave at CG [mm]")
        axes[1].set_ylabel("body pitch [mrad]\n(+ nose down)")
        axes[1].set_xlabel("time [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        axes[0].set_title("Body motion estimates")
        written += _save(fig, out, "body_motion", pdf)
        _close(fig)

    # 4. Preview snapshots: around the moment the most prominent feature is in view, over the
    # distance ahead of the front axle (what the suspension controller sees).
    previews = log.preview_snapshots
    if previews:
        fig, ax = plt.subplots(figsize=(11, 4.5))
        road = None
        if have_truth:
            tx, tz = log.truth_road()
            road = lambda x: np.interp(x, tx, tz)  # noqa: E731
        for pv in previews:
            ahead = np.arange(pv.num_points) * pv.spacing_m
            line, = ax.plot(ahead, 1e3 * _masked(pv.height_m, pv.valid), lw=1.8,
                            label=f"t = {(pv.utime - t0) / 1e6:.2f} s")
            if road is not None:
                ax.plot(ahead, 1e3 * road(pv.front_axle_distance_m + ahead), "--", lw=0.8, color=line.get_color())
        ax.set_xlabel("distance ahead of the front axle [m] (0 = under the front wheel)")
        ax.set_ylabel("previewed road height [mm]")
        ax.set_title("Preview (ROAD_PREVIEW) around the largest feature; dashed: true road" if road is not None
                     else "Preview (ROAD_PREVIEW) around the largest feature")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written += _save(fig, out, "preview", pdf)
        _close(fig)

    # 5. Estimator status.
    status = log.status
    if status:
        t = np.array([(s.utime - t0) / 1e6 for s in status])
        fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
        names = [c.channel for c in status[0].channels]
        for j, name in enumerate(names):
            axes[0].plot(t, [s.channels[j].rate_hz if j < len(s.channels) else np.nan for s in status], marker=".", label=name)
        axes[0].set_ylabel("receive rate [Hz]")
        axes[0].legend(fontsize=8, ncol=3)
        axes[0].grid(alpha=0.3)
        states = ["STARTING", "OK", "DEGRADED", "STOPPED"]
        axes[1].step(t, [s.state for s in status], where="post")
        axes[1].set_yticks(range(4), states)
        axes[1].set_xlabel("time [s]")
        axes[1].grid(alpha=0.3)
        axes[0].set_title("Estimator status (ESTIMATOR_STATUS)")
        written += _save(fig, out, "status", pdf)
        _close(fig)
    return written
