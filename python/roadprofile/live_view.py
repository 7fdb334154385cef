"""`roadprofile plot --live`: the last seconds of the raw and compensated profiles and the preview,
redrawn at 10 Hz or more, for the in-car screen during tests. Headless (no display, or -o FILE),
it draws into a PNG instead."""

from __future__ import annotations

import sys
import time
from collections import deque

import numpy as np

from roadprofile.lcm_util import DecodeError, decode_any


class LiveBuffers:
    """The last `seconds` of ROAD_PROFILE per laser and the newest ROAD_PREVIEW."""

    def __init__(self, seconds: float, profile_channel: str = "ROAD_PROFILE", preview_channel: str = "ROAD_PREVIEW"):
        self.seconds = seconds
        self.profile: dict[str, deque] = {}
        self.preview = None
        self.frames = 0
        self.messages = 0        # every message on the bus, drawn or not
        self.behind_frames = 0   # frames after which messages were still waiting
        self.channels = (profile_channel, preview_channel)

    def on_message(self, channel, data):
        self.messages += 1
        if channel not in self.channels:
            return  # counted, not drawn: decoding every sensor message would cost the frame rate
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


def _drain(lc, budget_s: float) -> bool:
    """Handles every message waiting, for at most budget_s; True if some were still waiting."""
    t = time.monotonic()
    while time.monotonic() - t < budget_s:
        if lc.handle_timeout(0) <= 0:
            return False
    return True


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


def _pad(ax, fraction: float = 0.5):
    """Widens the y limits by a fraction of their span, so that the data can move before the
    figure must be drawn again: a full draw takes 100-200 ms, against 67 ms per frame at 15 Hz,
    and a drive's start and a bump each grow the data's span several times over."""
    y0, y1 = ax.get_ylim()
    span = max(y1 - y0, 1e-6)
    ax.set_ylim(y0 - fraction * span, y1 + fraction * span)


def run_live(args) -> int:
    import matplotlib
    import os
    headless = args.output is not None or not os.environ.get("DISPLAY")
    if headless:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import lcm
    from roadprofile.config import Config
    from roadprofile.lcm_util import bus_url
    url = bus_url(args.lcm_url, Config().estimator["lcm_url"])
    # A full redraw stalls the view for about 100 ms, 200 messages at the paper's rates: ask for
    # a receive buffer that holds a second of them (the kernel caps it at net.core.rmem_max).
    listen = url
    if url.startswith("udpm://") and "recv_buf_size" not in url:
        listen = url + ("&" if "?" in url else "?") + "recv_buf_size=2097152"
    lc = lcm.LCM(listen)
    est = Config().estimator
    buf = LiveBuffers(args.window_s, est["profile_channel"], est["preview_channel"])
    # LCM queues 30 messages per subscription by default, 15 ms at the paper's rates: a redraw
    # would drop the rest. Room for two seconds of them.
    lc.subscribe(".*", buf.on_message).set_queue_capacity(4000)
    print(f"live view: listening on {url} (Ctrl-C or closing the window stops)", file=sys.stderr, flush=True)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6))
    ax1.set_xlabel("time [s] (0 = now)")
    ax1.set_ylabel("road height [mm]")
    ax1.set_xlim(-args.window_s, 0)
    ax1.grid(alpha=0.3)
    ax2.set_xlabel("distance ahead of the front axle [m]")
    ax2.set_ylabel("preview [mm]")
    ax2.grid(alpha=0.3)
    (preview_line,) = ax2.plot([], [], color="tab:green", label="ROAD_PREVIEW")
    lines: dict[str, tuple] = {}
    t0 = time.monotonic()
    last = 0.0
    background = None  # the figure without its lines, while the axes' limits hold
    frame_s = 1.0 / 15.0  # redraw at 15 Hz
    shown_behind = False
    title = fig.suptitle(f"roadprofile live on {url}")
    try:
        while args.duration_s is None or time.monotonic() - t0 < args.duration_s:
            # Every message that has come, for at most a frame's time; then wait for the next
            # frame taking messages as they come. Still data waiting after a frame's time: the
            # view is falling behind the bus, and says so.
            behind = _drain(lc, frame_s)
            while (rest := last + frame_s - time.monotonic()) > 0:
                lc.handle_timeout(max(1, int(rest * 1000)))
            last = time.monotonic()
            if behind != shown_behind:
                shown_behind = behind
                title.set_text(f"roadprofile live on {url}" + ("  -  FALLING BEHIND" if behind else ""))
                background = None  # the title is in the background: draw it again
            buf.behind_frames += 1 if behind else 0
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
    dt = max(time.monotonic() - t0, 1e-9)  # the view's time (not the PNG's writing below)
    if args.output:
        from roadprofile.outputs import save_figure
        save_figure(fig, args.output, dpi=100)
    print(f"live view: {buf.frames} frames in {dt:.1f} s ({buf.frames / dt:.1f} Hz), {buf.messages} messages "
          f"({buf.messages / dt:.0f}/s)" + (f", fell behind the bus after {buf.behind_frames} frames"
                                            if buf.behind_frames else ", kept up with the bus"), file=sys.stderr)
    return 0
