"""Figures of a roadprofile log, for a test-day report: one PNG (and optionally PDF) per figure.

Gaps and invalid stretches are not drawn through: invalid samples become NaN (matplotlib breaks
the line there) and are shaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roadprofile.logio import LogContents, profile_arrays, truth_arrays
from roadprofile.outputs import output_folder, save_figure


def _masked(values, valid):
    out = np.array(values, float)
    out[~np.asarray(valid, bool)] = np.nan
    return out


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


def _save(fig, out: Path, name: str, pdf: bool) -> list[Path]:
    fig.tight_layout()
    paths = [save_figure(fig, out / f"{name}.png", dpi=130)]
    if pdf:
        paths.append(save_figure(fig, out / f"{name}.pdf"))
    return paths


def make_figures(log: LogContents, out_dir: str, pdf: bool = False, profile_channel="ROAD_PROFILE",
                 preview_channel="ROAD_PREVIEW", status_channel="ESTIMATOR_STATUS") -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = output_folder(out_dir)
    written: list[Path] = []
    prof_msgs = log.channel(profile_channel)
    truth_msgs = log.channel("SIM_TRUTH")
    ids = sorted({m.sensor_id for m in prof_msgs})
    inputs = [m.utime for name, ch in log.messages.items() if name not in (profile_channel, preview_channel, status_channel)
              for m in ch[:50] if getattr(m, "utime", 0) > 0]
    t0 = min(inputs, default=min((m.utime for m in prof_msgs), default=0))

    # 1. Raw vs compensated over time (the paper's Fig. 5, 8, 9), truth if known.
    if ids:
        fig, axes = plt.subplots(len(ids), 1, figsize=(11, 3.6 * len(ids)), sharex=True, squeeze=False)
        for ax, sid in zip(axes[:, 0], ids):
            p = profile_arrays(prof_msgs, sid)
            t = (p["utime"] - t0) / 1e6
            ax.plot(t, 1e3 * _masked(p["raw_height_m"], p["valid"]), color="tab:red", lw=1, label="raw (uncompensated)")
            ax.plot(t, 1e3 * _masked(p["height_m"], p["valid"]), color="tab:blue", lw=1.2, label="compensated")
            if truth_msgs:
                tr = truth_arrays(truth_msgs, sid)
                ax.plot((tr["utime"] - t0) / 1e6, 1e3 * tr["road_height_m"], "k--", lw=0.8, label="true road")
            _shade_invalid(ax, t, p["valid"])
            ax.set_ylabel(f"{sid} road height [mm]")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("time [s]")
        axes[0, 0].set_title("Road height from the lasers: raw signal and compensated for body heave and pitch")
        written += _save(fig, out, "profile_vs_time", pdf)
        plt.close(fig)

        # 2. Over distance, with the error against truth.
        rows = 2 if truth_msgs else 1
        fig, axes = plt.subplots(rows, 1, figsize=(11, 3.8 * rows), sharex=True, squeeze=False)
        for sid in ids:
            p = profile_arrays(prof_msgs, sid)
            axes[0, 0].plot(p["distance_m"], 1e3 * _masked(p["height_m"], p["valid"]), lw=1, label=f"{sid} compensated")
            if truth_msgs:
                tr = truth_arrays(truth_msgs, sid)
                index = {u: i for i, u in enumerate(tr["utime"])}
                ok = np.array([u in index for u in p["utime"]]) & p["valid"]
                ti = np.array([index[u] for u in p["utime"][ok]], int)
                from roadprofile.scoring import highpass_distance
                g, hp = highpass_distance(tr["footprint_distance_m"][ti], p["height_m"][ok] - tr["road_height_m"][ti])
                axes[1, 0].plot(g, 1e3 * hp, lw=0.8, label=f"{sid} error (20 m high-passed)")
        if truth_msgs:
            pts = sorted((l.footprint_distance_m, l.road_height_m) for m in truth_msgs for l in m.lasers[:1])
            x, z = np.array(pts).T
            axes[0, 0].plot(x, 1e3 * z, "k--", lw=0.8, label="true road")
            axes[1, 0].set_ylabel("error [mm]")
            axes[1, 0].grid(alpha=0.3)
            axes[1, 0].legend(fontsize=8)
        axes[0, 0].set_ylabel("road height [mm]")
        axes[0, 0].grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        axes[-1, 0].set_xlabel("distance along the path [m]")
        axes[0, 0].set_title("Road profile over distance")
        written += _save(fig, out, "profile_vs_distance", pdf)
        plt.close(fig)

        # 3. Body heave and pitch estimates (the paper's Fig. 7).
        p = profile_arrays(prof_msgs, ids[0])
        t = (p["utime"] - t0) / 1e6
        fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
        axes[0].plot(t, 1e3 * _masked(p["heave_m"], p["valid"]), label="estimated")
        axes[1].plot(t, 1e3 * _masked(p["pitch_rad"], p["valid"]), label="estimated")
        if truth_msgs:
            tr = truth_arrays(truth_msgs, ids[0])
            tt = (tr["utime"] - t0) / 1e6
            axes[0].plot(tt, 1e3 * tr["heave_m"], "k--", lw=0.8, label="true")
            axes[1].plot(tt, 1e3 * tr["pitch_rad"], "k--", lw=0.8, label="true")
        axes[0].set_ylabel("body heave at CG [mm]")
        axes[1].set_ylabel("body pitch [mrad]\n(+ nose down)")
        axes[1].set_xlabel("time [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        axes[0].set_title("Body motion estimates")
        written += _save(fig, out, "body_motion", pdf)
        plt.close(fig)

    # 4. Preview snapshots: around the moment the most prominent feature is in view, over the
    # distance ahead of the front axle (what the suspension controller sees).
    previews = log.channel(preview_channel)
    if previews:
        fig, ax = plt.subplots(figsize=(11, 4.5))
        peaks = np.array([np.nanmax(_masked(pv.height_m, pv.valid)) if any(pv.valid) else -np.inf for pv in previews])
        k = int(np.argmax(peaks))
        step = max(1, int(round(0.04 * len(previews) / max(1.0, (previews[-1].utime - previews[0].utime) / 1e6))))
        picks = sorted({min(max(k + d * step, 0), len(previews) - 1) for d in (0, 1, 2, 3, 4)})
        road = None
        if truth_msgs:
            pts = sorted((l.footprint_distance_m, l.road_height_m) for m in truth_msgs for l in m.lasers)
            tx, tz = np.array(pts).T
            road = lambda x: np.interp(x, tx, tz)  # noqa: E731
        for i in picks:
            pv = previews[i]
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
        plt.close(fig)

    # 5. Estimator status.
    status = log.channel(status_channel)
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
        plt.close(fig)
    return written
