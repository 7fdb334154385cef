"""`roadprofile spy`: watch the bus.

- default: lcm-spy (the GUI) with the project's Java types on its classpath, so every channel is
  decoded; with --log FILE the log is played onto a private bus (lcm-logplayer) for it;
- --text: a terminal table for a headless in-car PC over ssh: per channel the rate, count, last
  utime and the last message's key fields, with a warning when a channel runs below its
  configured rate.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import deque

from roadprofile.cli_common import HelpFormatter, add_config, add_version
from roadprofile.lcm_util import DecodeError, bus_url, decode_any, isolated_url, lcm_env, real_lcm_binary, types_jar


def add_parser(sub):
    p = sub.add_parser("spy", help="watch the bus: lcm-spy with our types, or a terminal table (--text)",
                       description=__doc__, formatter_class=HelpFormatter)
    p.add_argument("--text", action="store_true", help="terminal table instead of the lcm-spy window")
    p.add_argument("--log", metavar="FILE", help="spy on a recorded log (played with lcm-logplayer); --text stops at its end")
    p.add_argument("--lcm-url", help="LCM URL (default: $LCM_DEFAULT_URL, else estimator.lcm_url of the config)")
    add_version(p, "roadprofile spy")
    add_config(p, "config with the expected channel rates")
    p.add_argument("--duration-s", type=float, help="--text: stop after this long and print the table once")
    p.add_argument("--speed", type=float, default=1.0, help="--log: playback speed, times real time (lcm-logplayer's --speed)")
    p.set_defaults(run=run)
    return p


def expected_rates(cfg) -> dict:
    s, e = cfg.sensors, cfg.estimator
    rates = {s["imu_channel"]: s["rate_hz"], s["corner_accel_channel"]: s["rate_hz"], s["speed_channel"]: s["speed_rate_hz"],
             e["preview_channel"]: e["preview_rate_hz"], e["status_channel"]: e["status_rate_hz"], "SIM_TRUTH": s["rate_hz"]}
    for l in cfg.lasers:
        rates[l["channel"]] = s["rate_hz"]
    rates[e["profile_channel"]] = s["rate_hz"] * len(cfg.lasers)
    return rates


def key_fields(m) -> str:
    name = type(m).__name__
    if name == "laser_height_t":
        return f"{m.sensor_id} d={m.distance_m:.4f} m valid={m.valid}"
    if name == "imu_t":
        return f"f_z={m.accel_mps2[2]:.3f} m/s2 pitch rate={m.gyro_radps[1]:+.4f} rad/s"
    if name == "corner_accel_t":
        return "body " + " ".join(f"{v:.2f}" for v in m.body_mps2)
    if name == "vehicle_speed_t":
        return f"v={m.speed_mps:.2f} m/s valid={m.valid}"
    if name == "road_profile_t":
        return f"{m.sensor_id} x={m.distance_m:.2f} m h={1e3 * m.height_m:+.1f} mm valid={m.valid}"
    if name == "road_preview_t":
        return f"axle at {m.front_axle_distance_m:.2f} m, {sum(m.valid)}/{m.num_points} points valid"
    if name == "estimator_status_t":
        states = ["STARTING", "OK", "DEGRADED", "STOPPED"]
        return f"{states[m.state] if 0 <= m.state < 4 else m.state} {fault_names(m.fault_flags)} ({m.mode})"
    if name == "sim_truth_t":
        return f"axle at {m.front_axle_distance_m:.2f} m heave={1e3 * m.body_heave_m:+.1f} mm"
    return name


# ESTIMATOR_STATUS fault bits (cpp/core/estimator.hpp, namespace faults).
FAULTS = {1: "no IMU", 2: "no speed", 4: "no laser", 8: "no corner accel", 16: "inertial gap", 32: "clock reset",
          64: "stopped", 128: "warming up"}


def fault_names(flags: int) -> str:
    names = [n for bit, n in FAULTS.items() if flags & bit]
    unknown = flags & ~sum(FAULTS)
    if unknown:
        names.append(f"0x{unknown:x}")
    return ", ".join(names) if names else "no faults"


WIDTH = 80  # a terminal over ssh


class ChannelTable:
    """Counts and rates per channel (rates over the last `window_s` of arrival time)."""

    def __init__(self, expected: dict, window_s: float = 2.0):
        self.expected = expected
        self.window = window_s
        self.arrivals: dict[str, deque] = {}
        self.count: dict[str, int] = {}
        self.last: dict[str, str] = {}
        self.last_arrival: dict[str, float] = {}
        self.bad: dict[str, int] = {}

    def on_message(self, channel: str, data: bytes, now: float):
        self.count[channel] = self.count.get(channel, 0) + 1
        q = self.arrivals.setdefault(channel, deque())
        q.append(now)
        self.last_arrival[channel] = now
        try:
            m = decode_any(data)
            self.last[channel] = key_fields(m)
        except DecodeError as exc:
            self.bad[channel] = self.bad.get(channel, 0) + 1
            self.last[channel] = f"undecodable: {exc}"

    def rate(self, channel: str, now: float) -> float:
        q = self.arrivals.get(channel, deque())
        while q and q[0] < now - self.window:
            q.popleft()
        return len(q) / self.window

    def render(self, now: float) -> str:
        lines = [f"{'channel':16s} {'rate Hz':>7s}  {'count':>8s} {'age s':>6s}  last message", "-" * WIDTH]
        warnings = []
        for ch in sorted(set(self.count) | set(self.expected)):
            r = self.rate(ch, now)
            want = self.expected.get(ch)
            flag = ""
            if want and ch in self.count and r < 0.8 * want:
                flag = " !"
                warnings.append(f"WARNING: {ch} at {r:.1f} Hz, expected {want:g} Hz")
            if ch not in self.count:
                if want and ch not in ("SIM_TRUTH",):
                    warnings.append(f"WARNING: {ch} silent (expected {want:g} Hz)")
                continue
            row = (f"{ch[:16]:16s} {r:7.1f}{flag:2s}{self.count[ch]:8d} {now - self.last_arrival[ch]:6.2f}  "
                   f"{self.last.get(ch, '')}")
            lines.append(row if len(row) <= WIDTH else row[:WIDTH - 1] + "…")
        return "\n".join(lines + [""] + [w[:WIDTH] for w in warnings])


def run_text(url: str, expected: dict, duration_s: float | None, player=None) -> int:
    """The table of the bus until duration_s, Ctrl-C, or (with player, the lcm-logplayer of
    --log) the end of the log: once the player has exited, what it sent is drained and the table
    printed."""
    import lcm
    try:
        lc = lcm.LCM(url)
    except RuntimeError:
        print(f"roadprofile spy: error: cannot open LCM at {url} (a URL is udpm://ADDR:PORT?ttl=0, "
              "or see LCM's lcm_create docs)", file=sys.stderr)
        return 2
    table = ChannelTable(expected)
    # Room for two seconds of the bus (LCM's default is 30 messages per subscription, 15 ms).
    lc.subscribe(".*", lambda ch, data: table.on_message(ch, data, time.monotonic())).set_queue_capacity(4000)
    t0 = last_draw = time.monotonic()
    interactive = sys.stdout.isatty() and duration_s is None
    try:
        while duration_s is None or time.monotonic() - t0 < duration_s:
            if player is not None and player.poll() is not None:
                while lc.handle_timeout(300) > 0:  # the messages still on their way
                    pass
                break
            lc.handle_timeout(100)
            now = time.monotonic()
            if interactive and now - last_draw > 0.5:
                sys.stdout.write("\x1b[H\x1b[2J" + f"roadprofile spy on {url}  (Ctrl-C quits)\n\n" + table.render(now) + "\n")
                sys.stdout.flush()
                last_draw = now
    except KeyboardInterrupt:
        pass
    print(table.render(time.monotonic()))
    if player is not None and player.poll() not in (None, 0):
        print(f"roadprofile spy: error: lcm-logplayer failed (exit {player.returncode})", file=sys.stderr)
        return 1
    return 0


def run(args) -> int:
    from roadprofile.config import Config, ConfigError
    from roadprofile.logio import LogError, check_log_file
    try:
        cfg = Config(args.config)
        if args.log:
            check_log_file(args.log)
        url = bus_url(args.lcm_url, cfg.estimator["lcm_url"])
    except (ConfigError, LogError, ValueError, OSError) as exc:
        print(f"roadprofile spy: error: {exc}", file=sys.stderr)
        return 2
    player = None
    if args.log:
        url = args.lcm_url or isolated_url()
        player = subprocess.Popen([real_lcm_binary("lcm-logplayer"), f"--lcm-url={url}", f"--speed={args.speed}", args.log],
                                  start_new_session=True, env=lcm_env())
    try:
        if args.text:
            return run_text(url, expected_rates(cfg), args.duration_s, player)
        jar = types_jar()
        if not os.path.exists(jar):
            print(f"roadprofile spy: {jar} not found: build first (./tools/test)", file=sys.stderr)
            return 2
        env = dict(lcm_env(), CLASSPATH=jar)
        # lcm-spy (a script that starts Java) in a process group of its own, stopped with this
        # command whatever stops it: Ctrl-C, kill (SIGTERM) or the terminal going away (SIGHUP).
        gui = subprocess.Popen([real_lcm_binary("lcm-spy"), f"--lcm-url={url}"], env=env, start_new_session=True)

        def stop(signum, frame):
            raise KeyboardInterrupt

        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, stop)
        try:
            return gui.wait()
        finally:
            if gui.poll() is None:
                os.killpg(gui.pid, signal.SIGTERM)
                try:
                    gui.wait(5)
                except subprocess.TimeoutExpired:
                    os.killpg(gui.pid, signal.SIGKILL)
                    gui.wait()
    except KeyboardInterrupt:
        return 130
    finally:
        if player is not None and player.poll() is None:
            os.killpg(player.pid, signal.SIGINT)
            player.wait(5)
