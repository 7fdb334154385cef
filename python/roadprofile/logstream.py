"""An estimator log read in one pass into arrays, in bounded memory: what `roadprofile plot` and the
scorer need of it, and nothing more.

read_log (logio.py) keeps every message as a Python object: about 1.3 GB for ten minutes of a
drive. Here each road point and truth sample becomes a few numbers in typed arrays, the previews
are scored as they come (an error per road cell) and kept only around the largest feature (the
figure's snapshots), the status messages (1 Hz) are kept. An hour of log fits in a few hundred MB.
"""

from __future__ import annotations

import os
import struct
from array import array
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from roadprofile.lcm_util import DecodeError, decode_any
from roadprofile.logio import LogError, check_log_file, intact_length

# Distances and times in 64 bits (51 km per hour at 50 km/h: a 32-bit float would be off by
# millimetres); heights, heave and pitch in 32 (their values are below a metre: a 32-bit float is
# good to 0.1 um there), which saves a third of the memory.
PROFILE_FIELDS = {"utime": "q", "distance_m": "d", "height_m": "f", "raw_height_m": "f", "heave_m": "f",
                  "pitch_rad": "f", "valid": "b"}
TRUTH_FIELDS = {"utime": "q", "front_axle_distance_m": "d", "heave_m": "f", "pitch_rad": "f",
                "footprint_distance_m": "d", "road_height_m": "f"}
PREVIEW_CELL_M = 0.01  # the preview's errors are averaged per road cell of this size


def _columns(spec: dict) -> dict:
    return {k: array(t) for k, t in spec.items()}


def _to_numpy(cols: dict, spec: dict) -> dict:
    # Views of the arrays' buffers, not copies: the peak memory stays at one copy of the data.
    dt = {"q": np.int64, "d": np.float64, "f": np.float32, "b": np.int8}
    out = {}
    for k, t in spec.items():
        a = np.frombuffer(cols[k], dtype=dt[t]) if len(cols[k]) else np.zeros(0, dt[t])
        out[k] = a.view(np.bool_) if t == "b" else a
    return out


class _CellSums:
    """Sums and counts per integer cell, in fixed blocks allocated as the road reaches them (no
    copy of the whole as it grows; an hour of road is millions of cells)."""

    BLOCK = 1 << 18  # cells per block: 2.6 km of road at 1 cm

    def __init__(self):
        # block index -> (sums, counts). Sums in 32 bits: errors of millimetres summed over at
        # most thousands of previews keep 1e-10 m.
        self.blocks: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def add(self, cells: np.ndarray, values: np.ndarray):
        if cells.size == 0:
            return
        b = cells // self.BLOCK
        for k in np.unique(b):
            sel = b == k
            if int(k) not in self.blocks:
                self.blocks[int(k)] = (np.zeros(self.BLOCK, np.float32), np.zeros(self.BLOCK, np.int32))
            sums, counts = self.blocks[int(k)]
            i = cells[sel] - int(k) * self.BLOCK
            np.add.at(sums, i, values[sel])
            np.add.at(counts, i, 1)

    def extent(self) -> tuple[int, int] | None:
        """The first and the last cell with a value."""
        if not self.blocks:
            return None
        lo, hi = min(self.blocks), max(self.blocks)
        first = lo * self.BLOCK + int(np.flatnonzero(self.blocks[lo][1])[0])
        last = hi * self.BLOCK + int(np.flatnonzero(self.blocks[hi][1])[-1])
        return first, last

    def strided(self, first: int, stop: int, step: int) -> tuple[np.ndarray, np.ndarray]:
        """(sums, counts) of the cells first, first + step, ... below stop (zero where none)."""
        n = max(0, -(-(stop - first) // step))
        sums, counts = np.zeros(n, np.float64), np.zeros(n, np.int32)
        for k, (bs, bc) in self.blocks.items():
            a, b = k * self.BLOCK, (k + 1) * self.BLOCK
            j0 = max(0, -(-(a - first) // step))  # the first grid cell in this block
            j1 = min(n, -(-(b - first) // step))
            if j1 <= j0:
                continue
            idx = first + np.arange(j0, j1) * step - a
            sums[j0:j1] = bs[idx]
            counts[j0:j1] = bc[idx]
        return sums, counts


@dataclass
class LogArrays:
    path: str
    size_bytes: int
    damaged_at_byte: int | None = None
    counts: dict = field(default_factory=dict)          # messages per channel
    undecodable: dict = field(default_factory=dict)
    first_input_utime: int | None = None                # of the channels that are not outputs
    first_utime: dict = field(default_factory=dict)     # per channel, the utime of its first message
    last_utime: dict = field(default_factory=dict)
    profile: dict = field(default_factory=dict)         # sensor_id -> PROFILE_FIELDS arrays
    truth: dict = field(default_factory=dict)           # sensor_id -> TRUTH_FIELDS arrays
    status: list = field(default_factory=list)
    preview_count: int = 0
    preview_snapshots: list = field(default_factory=list)  # previews around the largest feature
    preview_cells: _CellSums = field(default_factory=_CellSums)  # error per road cell (with truth)

    @property
    def ids(self):
        return sorted(self.profile)

    def rate_hz(self, channel: str) -> float | None:
        a, b = self.first_utime.get(channel), self.last_utime.get(channel)
        n = self.counts.get(channel, 0)
        return (n - 1) / ((b - a) * 1e-6) if a is not None and b is not None and b > a and n > 1 else None

    def truth_road(self, first_laser_only: bool = False):
        """The true road as (x, z) sorted by x, from the truth samples of the lasers."""
        ids = list(self.truth)[:1] if first_laser_only else list(self.truth)
        if not ids:
            return np.zeros(0), np.zeros(0)
        x = np.concatenate([self.truth[i]["footprint_distance_m"] for i in ids])
        z = np.concatenate([self.truth[i]["road_height_m"] for i in ids])
        o = np.lexsort((z, x))
        return x[o], z[o]


def stream_log(path: str, profile_channel="ROAD_PROFILE", preview_channel="ROAD_PREVIEW",
               status_channel="ESTIMATOR_STATUS", truth_channel="SIM_TRUTH", road=None, progress: bool = False,
               from_m: float | None = None, to_m: float | None = None) -> LogArrays:
    """Reads the log once. road(x): the true road for the preview's score (default: the truth
    samples'). from_m/to_m keep only road points, truth and previews in that distance range."""
    import lcm
    check_log_file(path)
    out = LogArrays(path, os.path.getsize(path))
    prof_cols: dict = {}
    truth_cols: dict = {}
    truth_ids: list | None = None
    outputs = {profile_channel, preview_channel, status_channel, truth_channel}
    inside = (lambda x: (from_m is None or x >= from_m) & (to_m is None or x <= to_m))

    # The previews wait until the truth has passed their instant (for the true front axle then
    # and the road under them); recent truth is kept to score them.
    pending: deque = deque()
    recent_axle: dict = {}
    recent_axle_order: deque = deque()
    recent_road: deque = deque(maxlen=8000)
    newest_truth = [None]
    best = {"peak": -np.inf, "step": None, "taken": 0}
    last_preview_utime = [None]

    def score_previews(final: bool):
        if not pending:
            return
        if road is None:
            if not recent_road:
                if final:
                    pending.clear()
                return
            pts = np.array(recent_road)
            o = np.lexsort((pts[:, 1], pts[:, 0]))
            rx, rz = pts[o, 0], pts[o, 1]
            rd = lambda x: np.interp(x, rx, rz)  # noqa: E731
        else:
            rd = road
        while pending and (final or (newest_truth[0] is not None and pending[0][0] <= newest_truth[0] - 500_000)):
            utime, ahead, heights = pending.popleft()
            axle = recent_axle.get(utime)
            if axle is None:
                continue
            x_true = axle + ahead
            out.preview_cells.add(np.round(x_true / PREVIEW_CELL_M).astype(np.int64), heights - rd(x_true))

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=out.size_bytes, unit="B", unit_scale=True, desc=f"reading {os.path.basename(path)}",
                   leave=False)
    log = lcm.EventLog(path, "r")
    done = 0
    try:
        while True:
            try:
                ev = log.read_next_event()
            except (OSError, ValueError):
                break
            if ev is None:
                break
            ch = ev.channel
            out.counts[ch] = out.counts.get(ch, 0) + 1
            if bar is not None:
                done += len(ev.data) + len(ch) + 20
                if done > 4_000_000:
                    bar.update(done)
                    done = 0
            if ch not in outputs:
                # An input: its utime (every roadprofile message starts with it after the
                # fingerprint) for the time axis and the rates; not decoded.
                if len(ev.data) >= 16:
                    u = struct.unpack(">q", ev.data[8:16])[0]
                    out.first_utime.setdefault(ch, u)
                    out.last_utime[ch] = u
                    if out.first_input_utime is None and u > 0:
                        out.first_input_utime = u
                continue
            try:
                m = decode_any(ev.data)
            except DecodeError:
                out.undecodable[ch] = out.undecodable.get(ch, 0) + 1
                continue
            u = getattr(m, "utime", 0)
            out.first_utime.setdefault(ch, u)
            out.last_utime[ch] = u
            if ch == profile_channel:
                if not inside(m.distance_m):
                    continue
                c = prof_cols.setdefault(m.sensor_id, _columns(PROFILE_FIELDS))
                c["utime"].append(m.utime)
                c["distance_m"].append(m.distance_m)
                c["height_m"].append(m.height_m)
                c["raw_height_m"].append(m.raw_height_m)
                c["heave_m"].append(m.body_heave_m)
                c["pitch_rad"].append(m.body_pitch_rad)
                c["valid"].append(1 if m.valid else 0)
            elif ch == truth_channel:
                if truth_ids is None:
                    truth_ids = [l.sensor_id for l in m.lasers]
                newest_truth[0] = m.utime
                recent_axle[m.utime] = m.front_axle_distance_m
                recent_axle_order.append(m.utime)
                while len(recent_axle_order) > 4000:
                    recent_axle.pop(recent_axle_order.popleft(), None)
                for sid, l in zip(truth_ids, m.lasers):
                    recent_road.append((l.footprint_distance_m, l.road_height_m))
                    if not inside(l.footprint_distance_m):
                        continue
                    c = truth_cols.setdefault(sid, _columns(TRUTH_FIELDS))
                    c["utime"].append(m.utime)
                    c["front_axle_distance_m"].append(m.front_axle_distance_m)
                    c["heave_m"].append(m.body_heave_m)
                    c["pitch_rad"].append(m.body_pitch_rad)
                    c["footprint_distance_m"].append(l.footprint_distance_m)
                    c["road_height_m"].append(l.road_height_m)
                if len(pending) > 50:
                    score_previews(False)
            elif ch == preview_channel:
                if not inside(m.front_axle_distance_m):
                    continue
                out.preview_count += 1
                valid = np.array(m.valid, bool)
                heights = np.array(m.height_m)
                ahead_all = np.arange(m.num_points) * m.spacing_m
                if valid.any():
                    pending.append((m.utime, ahead_all[valid], heights[valid]))
                # The snapshots: the preview with the highest valid point so far and those
                # every 40 ms after it (five in all).
                if best["step"] is None and last_preview_utime[0] is not None and m.utime > last_preview_utime[0]:
                    best["step"] = max(1, int(round(0.04 / ((m.utime - last_preview_utime[0]) * 1e-6))))
                last_preview_utime[0] = m.utime
                peak = float(np.max(heights[valid])) if valid.any() else -np.inf
                step = best["step"] or 1
                if peak > best["peak"]:
                    best.update(peak=peak, taken=0)
                    out.preview_snapshots = [m]
                elif out.preview_snapshots and len(out.preview_snapshots) < 5:
                    best["taken"] += 1
                    if best["taken"] % step == 0:
                        out.preview_snapshots.append(m)
            elif ch == status_channel:
                out.status.append(m)
        score_previews(True)
    finally:
        log.close()
        if bar is not None:
            bar.close()
    out.profile = {sid: _to_numpy(c, PROFILE_FIELDS) for sid, c in prof_cols.items()}
    out.truth = {sid: _to_numpy(c, TRUTH_FIELDS) for sid, c in truth_cols.items()}
    intact = intact_length(path)
    if intact < out.size_bytes:
        out.damaged_at_byte = intact
    return out


__all__ = ["LogArrays", "LogError", "stream_log"]
