"""Turns plant chunks into time-ordered LCM events and sends them to a log file or the bus.

An event's time is when it arrives, which is its utime for the 200 Hz sensors and utime plus the
latency for the GPS speed: the log holds the speed after messages with later utimes, as a real
car's log does.
"""

from __future__ import annotations

import heapq
import time

import numpy as np

from roadprofile.sim import lcm_pack

CHANNEL_ORDER = ("IMU", "CORNER_ACCEL", "LASERS", "SIM_TRUTH", "VEHICLE_SPEED")


def chunk_events(chunk: dict, start_utime: int, channels: dict, lasers, latency_s: float):
    """[(arrival_utime, order, channel, bytes)] for one plant chunk."""
    ut = start_utime + np.round(chunk["t_s"] * 1e6).astype(np.int64)
    ev = []

    def add(arrival, order, channel, msgs):
        ev.extend(zip(arrival.tolist(), [order] * len(msgs), [channel] * len(msgs), msgs))

    add(ut, 0, channels["imu"], lcm_pack.pack_imu(ut, chunk["imu_accel_mps2"], chunk["imu_gyro_radps"]))
    add(ut, 1, channels["corner"], lcm_pack.pack_corner(ut, chunk["corner_body_mps2"], chunk["corner_wheel_mps2"]))
    for i, (g, l) in enumerate(zip(lasers, chunk["lasers"])):
        add(ut, 2 + i, g.channel, lcm_pack.pack_laser(ut, g.sensor_id, l["distance_m"], l["valid"]))
    truth = [(g.sensor_id, l["footprint_distance_m"], l["road_height_m"]) for g, l in zip(lasers, chunk["lasers"])]
    add(ut, 10, channels["truth"], lcm_pack.pack_truth(ut, chunk["front_axle_distance_m"], chunk["speed_mps"],
                                                       chunk["heave_m"], chunk["pitch_rad"], truth))
    if chunk["speed_t_s"].size:
        su = start_utime + np.round(chunk["speed_t_s"] * 1e6).astype(np.int64)
        arrival = su + int(round(latency_s * 1e6))
        add(arrival, 11, channels["speed"], lcm_pack.pack_speed(su, chunk["speed_meas_mps"], chunk["speed_valid"]))
    ev.sort(key=lambda e: (e[0], e[1]))
    return ev


class EventSink:
    """Holds events back until nothing earlier can still come, then emits them in arrival order."""

    def __init__(self, emit):
        self.emit = emit
        self.pending: list = []

    def push(self, events, safe_until_utime: int):
        for e in events:
            heapq.heappush(self.pending, e)
        while self.pending and self.pending[0][0] <= safe_until_utime:
            self.emit(heapq.heappop(self.pending))

    def flush(self):
        while self.pending:
            self.emit(heapq.heappop(self.pending))


class LogWriter:
    """Writes events to an LCM log file (the same format lcm-logger writes)."""

    def __init__(self, path: str):
        import lcm
        self.log = lcm.EventLog(path, "w", overwrite=True)
        self.count = 0

    def __call__(self, e):
        self.log.write_event(e[0], e[2], e[3])
        self.count += 1

    def close(self):
        self.log.close()


class BusPublisher:
    """Publishes events on LCM at their arrival times, `rate` times faster than real time.

    The clock starts with the first event, not with the publisher: building the plant and its
    first chunk takes a while on a slow machine, and a clock started before would send that
    while's events in one burst, more than a receiver's socket buffer holds (sensors never do).
    """

    def __init__(self, url: str, rate: float, first_utime: int):
        import lcm
        self.lc = lcm.LCM(url)
        self.rate = rate
        self.t0_wall = None
        self.t0_utime = first_utime
        self.count = 0

    def __call__(self, e):
        if self.t0_wall is None:
            self.t0_wall = time.monotonic() - (e[0] - self.t0_utime) / 1e6 / self.rate
        due = self.t0_wall + (e[0] - self.t0_utime) / 1e6 / self.rate
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        self.lc.publish(e[2], e[3])
        self.count += 1

    def close(self):
        pass
