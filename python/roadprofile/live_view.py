"""`roadprofile plot --live`: the last seconds of the raw and compensated profiles and the preview,
redrawn at 10 Hz or more, for the in-car screen during tests. Headless (no display, or --save),
it draws into a PNG instead."""

from __future__ import annotations

import sys
import time
from collections import deque

import numpy as np

from roadprofile.lcm_util import DecodeError, decode_any


class LiveBuffers:
    """The last `seconds` of ROAD_PROFILE per laser and the newest ROAD_PREVIEW."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.profile: dict[str, deque] = {}
        self.preview = None
        self.frames = 0

    def on_message(self, channel, data):
        try:
            m = decode_any(data)
        except DecodeError:
            return
        name = type(m).__name__
        if name == "road_profile_t":
            q = self.profile.setdefault(m.sensor_id, deque())
            q.append((m.utime, m.raw_height_m, m.height_m if m.valid else np.nan))
            while q and q[0][0] < m.utime - self.seconds * 1e6:
                q.popleft()
        elif name == "road_preview_t":
            self.preview = m


def _outside(ax, artists, check_x: bool) -> bool:
    """Whether any of the artists' finite data leaves the axes' current limits."""
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    for a in artists:
        x, y = (np.asarray(v, float) for v in a.get_data())
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            continue
        if y[ok].min() < y0 or y[ok].max() > y1:
            return True
        if check_x and (x[ok].min() < x0 or x[ok].max() > x1):
            return True
    return False


def _pad(ax, fraction: float = 0.25):
    """Widens the y limits by a fraction of their span, so that the data can move a little
    before the figure must be drawn again."""
    y0, y1 = ax.get_ylim()
    span = max(y1 - y0, 1e-6)
    ax.set_ylim(y0 - fraction * span, y1 + fraction * span)


def run_live(args) -> int:
    import matplotlib
    import os
    headless = args.save is not None or not os.environ.get("DISPLAY")
    if headless:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import lcm
    from roadprofile.config import Config
    from roadprofile.lcm_util import bus_url
    url = bus_url(args.lcm_url, Config().estimator["lcm_url"])
    lc = lcm.LCM(url)
    buf = LiveBuffers(args.seconds)
    lc.subscribe(".*", buf.on_message)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6))
    ax1.set_xlabel("time [s] (0 = now)")
    ax1.set_ylabel("road height [mm]")
    ax1.set_xlim(-args.seconds, 0)
    ax1.grid(alpha=0.3)
    ax2.set_xlabel("distance ahead of the front axle [m]")
    ax2.set_ylabel("preview [mm]")
    ax2.grid(alpha=0.3)
    (preview_line,) = ax2.plot([], [], color="tab:green", label="ROAD_PREVIEW")
    fig.suptitle(f"roadprofile live on {url}")
    lines: dict[str, tuple] = {}
    t0 = time.monotonic()
    last = 0.0
    background = None  # the figure without its lines, while the axes' limits hold
    try:
        while args.duration_s is None or time.monotonic() - t0 < args.duration_s:
            lc.handle_timeout(10)
            now = time.monotonic()
            if now - last < 1.0 / 15.0:  # redraw at 15 Hz
                continue
            last = now
            # Update persistent lines; the whole figure is drawn again only when the axes' limits
            # must change (a full draw takes about 100 ms: too slow for 10 Hz), otherwise just the
            # lines over the saved background (blitting).
            full = background is None
            for sid, q in sorted(buf.profile.items()):
                if not q:
                    continue
                if sid not in lines:
                    raw, = ax1.plot([], [], lw=0.8, alpha=0.6, label=f"{sid} raw")
                    comp, = ax1.plot([], [], lw=1.3, label=f"{sid} compensated")
                    lines[sid] = (raw, comp)
                    ax1.legend(loc="upper left", fontsize=8)
                    full = True
                a = np.array(q)
                t = (a[:, 0] - a[-1, 0]) / 1e6
                lines[sid][0].set_data(t, 1e3 * a[:, 1])
                lines[sid][1].set_data(t, 1e3 * a[:, 2])
            full |= _outside(ax1, [l for pair in lines.values() for l in pair], check_x=False)
            if buf.preview is not None and buf.preview.num_points:
                p = buf.preview
                x = np.arange(p.num_points) * p.spacing_m
                h = np.where(np.array(p.valid, bool), np.array(p.height_m), np.nan)
                preview_line.set_data(x, 1e3 * h)
                full |= _outside(ax2, [preview_line], check_x=True)
            animated = [l for pair in lines.values() for l in pair] + [preview_line]
            if full:
                for ax in (ax1, ax2):
                    ax.relim()
                    ax.autoscale_view(scalex=ax is ax2)
                    _pad(ax)
                for l in animated:
                    l.set_visible(False)
                fig.canvas.draw()
                background = fig.canvas.copy_from_bbox(fig.bbox)
                for l in animated:
                    l.set_visible(True)
            fig.canvas.restore_region(background)
            for l in animated:
                l.axes.draw_artist(l)
            fig.canvas.blit(fig.bbox)
            buf.frames += 1
            if not headless:
                fig.canvas.flush_events()
                plt.pause(0.001)
    except KeyboardInterrupt:
        pass
    if args.save:
        from roadprofile.outputs import save_figure
        save_figure(fig, args.save, dpi=100)
    print(f"live view: {buf.frames} frames in {time.monotonic() - t0:.1f} s "
          f"({buf.frames / max(time.monotonic() - t0, 1e-9):.1f} Hz)", file=sys.stderr)
    return 0
