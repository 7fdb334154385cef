"""A log as a car's sensor network would deliver it: each sensor channel's messages delayed by its
own random latency (exponential, capped), each channel keeping its own order, all channels merged
in order of arrival. The log's timestamps are arrival times, so the result replays as a real
car's log would; messages keep their utime (the instant of measurement)."""

from __future__ import annotations

import lcm
import numpy as np

SENSOR_CHANNELS_DEFAULT = ("IMU", "CORNER_ACCEL", "VEHICLE_SPEED", "LASER_1", "LASER_2")


def delay_log(src: str, dst: str, mean_s: float = 0.020, cap_s: float = 0.150, seed: int = 0,
              channels=SENSOR_CHANNELS_DEFAULT) -> int:
    """Writes dst: src with every message of `channels` delayed; returns how many were delayed."""
    if mean_s < 0 or cap_s < 0:
        raise ValueError("latency mean and cap must be >= 0")
    rng = np.random.default_rng(seed)
    last = {}
    events = []
    for i, ev in enumerate(lcm.EventLog(src, "r")):
        t = ev.timestamp
        if ev.channel in channels:
            t = t + int(round(min(cap_s, rng.exponential(mean_s)) * 1e6)) if mean_s > 0 else t
            t = max(t, last.get(ev.channel, t))  # a channel keeps its own order
            last[ev.channel] = t
        events.append((t, i, ev.channel, ev.data))
    events.sort(key=lambda e: (e[0], e[1]))
    out = lcm.EventLog(dst, "w", overwrite=True)
    for t, _, ch, data in events:
        out.write_event(t, ch, data)
    out.close()
    return sum(1 for e in events if e[2] in channels)
