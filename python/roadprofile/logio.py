"""Reading roadprofile logs into arrays, tolerating damage: a truncated or corrupt log is read up
to the damage, and where it starts is reported."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from roadprofile.lcm_util import DecodeError, decode_any


class LogError(ValueError):
    """A file that is not an LCM log, or has none of the needed channels."""


@dataclass
class LogContents:
    path: str
    messages: dict = field(default_factory=dict)   # channel -> list of decoded messages
    arrival: dict = field(default_factory=dict)    # channel -> list of event timestamps (us)
    undecodable: dict = field(default_factory=dict)  # channel -> count
    damaged_at_byte: int | None = None             # where reading stopped early, if it did
    size_bytes: int = 0

    def channel(self, name):
        return self.messages.get(name, [])


LCM_SYNC = 0xEDA1DA01


def intact_length(path: str) -> int:
    """Bytes of the log that form whole events (sync word, header, channel, data); a damaged or
    truncated log is shorter than its file."""
    import struct
    size = os.path.getsize(path)
    if size == 0:
        return 0
    # Header by header, seeking over the payloads (a memory map would bring the whole file
    # into the process's resident memory: an hour of log is gigabytes).
    head = struct.Struct(">IqqII")
    off = 0
    with open(path, "rb", buffering=1 << 16) as f:
        while off + head.size <= size:
            f.seek(off)
            b = f.read(head.size)
            if len(b) < head.size:
                break
            sync, _, _, chan_len, data_len = head.unpack(b)
            end = off + head.size + chan_len + data_len
            if sync != LCM_SYNC or chan_len > 4096 or end > size:
                break
            off = end
    return off


def check_log_file(path: str) -> None:
    """LogError (one line) unless path is a regular file that starts as an LCM log does."""
    if not os.path.exists(path):
        raise LogError(f"{path}: no such file")
    if not os.path.isfile(path):
        # LCM's log reader seeks back after each event: on a pipe it silently drops every other one.
        raise LogError(f"{path}: not a regular file (LCM's log reader needs one; write the log to a file first)")
    if os.path.getsize(path) == 0:
        raise LogError(f"{path}: empty, not an LCM log")
    with open(path, "rb") as f:
        head = f.read(4)
    if head != LCM_SYNC.to_bytes(4, "big"):
        raise LogError(f"{path}: not an LCM log (it does not start with the LCM event sync word)")


def read_log(path: str, channels: set[str] | None = None) -> LogContents:
    import lcm
    check_log_file(path)
    out = LogContents(path, size_bytes=os.path.getsize(path))
    log = lcm.EventLog(path, "r")
    try:
        while True:
            try:
                ev = log.read_next_event()
            except (OSError, ValueError, RuntimeError):
                break
            if ev is None:
                break
            if channels is not None and ev.channel not in channels:
                continue
            try:
                m = decode_any(ev.data)
            except DecodeError:
                out.undecodable[ev.channel] = out.undecodable.get(ev.channel, 0) + 1
                continue
            out.messages.setdefault(ev.channel, []).append(m)
            out.arrival.setdefault(ev.channel, []).append(ev.timestamp)
    finally:
        log.close()
    intact = intact_length(path)
    if intact < out.size_bytes:
        out.damaged_at_byte = intact
    return out


def profile_arrays(msgs, sensor_id: str) -> dict:
    sel = [m for m in msgs if m.sensor_id == sensor_id]
    f = lambda name, dt=float: np.array([getattr(m, name) for m in sel], dtype=dt)  # noqa: E731
    return dict(utime=f("utime", np.int64), distance_m=f("distance_m"), height_m=f("height_m"),
                raw_height_m=f("raw_height_m"), heave_m=f("body_heave_m"), pitch_rad=f("body_pitch_rad"),
                valid=f("valid", bool))


def truth_arrays(msgs, sensor_id: str) -> dict:
    if not msgs:
        return {}
    idx = [l.sensor_id for l in msgs[0].lasers].index(sensor_id)
    return dict(utime=np.array([m.utime for m in msgs], np.int64),
                front_axle_distance_m=np.array([m.front_axle_distance_m for m in msgs]),
                heave_m=np.array([m.body_heave_m for m in msgs]),
                pitch_rad=np.array([m.body_pitch_rad for m in msgs]),
                footprint_distance_m=np.array([m.lasers[idx].footprint_distance_m for m in msgs]),
                road_height_m=np.array([m.lasers[idx].road_height_m for m in msgs]))
