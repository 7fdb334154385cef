"""Accuracy of an estimator output log against the simulated plant's truth (SIM_TRUTH).

Each laser's profile is scored sample by sample: its height against the true road height at the
same sample's true footprint (SIM_TRUTH at the same utime); the error signal is high-passed in the
distance domain to remove wavelengths longer than 20 m (4th-order Butterworth, zero phase, on a
uniform distance grid), and its RMS is reported, over the whole drive and over the flat 5 m after
a bump. The bump height error compares the estimated and true bump heights at the same samples.
Road position: the largest change of the position error over any 10 m of travel, and where that
worst 10 m starts (a start-up transient and a hill look alike in the figure, not in its place).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal


HIGHPASS_WAVELENGTH_M = 20.0
HIGHPASS_SPACING_M = 0.02  # the grid the errors are high-passed on
# Road profilers and ISO 8608 use wavelengths up to 300 ft (0.011 cycles/m): the long-wave band.
LONG_WAVELENGTH_M = 91.44


def highpass_distance(x_m: np.ndarray, e: np.ndarray, wavelength_m: float = HIGHPASS_WAVELENGTH_M,
                      spacing_m: float = HIGHPASS_SPACING_M):
    """High-pass e(x) in the distance domain; returns (grid, filtered) on a uniform grid."""
    if x_m.size == 0:
        return x_m, e
    x, e = np.asarray(x_m, float), np.asarray(e, float)
    if not (np.diff(x) > 1e-9).all():  # else already in order without repeats (a grid's cells)
        order = np.argsort(x)
        x, e = x[order], e[order]
        keep = np.concatenate([[True], np.diff(x) > 1e-9])
        x, e = x[keep], e[keep]
    if x.size < 4 or x[-1] - x[0] < 2 * spacing_m:
        return x, e - np.mean(e) if e.size else e
    grid = np.arange(x[0], x[-1], spacing_m)
    return grid, _highpass_grid(np.interp(grid, x, e), wavelength_m, spacing_m)


def _highpass_grid(eg: np.ndarray, wavelength_m: float, spacing_m: float, chunk: int = 1 << 19) -> np.ndarray:
    """The high-pass of samples on a uniform grid of spacing_m.

    Zero-phase (forward and backward). A long grid (an hour of driving is 2.5 million samples) is
    filtered in chunks of `chunk` samples, each with a margin of 10 wavelengths either side that is
    filtered and dropped: the filter's response decays by e^-10 within about 4 wavelengths, so
    the chunks join to within rounding, and the memory is that of one chunk."""
    sos = signal.butter(4, 1.0 / wavelength_m, "highpass", fs=1.0 / spacing_m, output="sos")
    n = eg.size
    margin = int(10 * wavelength_m / spacing_m)
    # Odd padding (point reflection about the end sample) continues the error's slope past the
    # ends, so that a slow drift (a wavelength far above the cut) scores as nothing; even padding
    # would fold it into a kink at each end and score the kink as short-wave error.
    def whole(part):
        return signal.sosfiltfilt(sos, part, padtype="odd", padlen=min(part.size - 1, int(3 * wavelength_m / spacing_m)))
    if n <= chunk + 2 * margin:
        return whole(eg)
    out = np.empty(n)
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        lo, hi = max(0, a - margin), min(n, b + margin)
        # Only the record's own ends are padded as its ends; inside, the margin is real data.
        out[a:b] = whole(eg[lo:hi])[a - lo:a - lo + (b - a)]
    return out


@dataclass
class LaserScore:
    sensor_id: str
    samples: int
    valid_fraction: float
    rms_mm: float
    raw_rms_mm: float
    after_bump_rms_mm: float | None
    raw_after_bump_rms_mm: float | None
    bump_height_error_mm: float | None
    position_drift_10m_cm: float
    position_error_mean_cm: float
    position_drift_worst_at_m: float | None = None  # true footprint where the worst 10 m starts
    rms_91m_mm: float | None = None  # the error high-passed at 91.44 m instead of 20 m
    # The level after a bump: the error minus its median over the metre before the bump, RMS over
    # the 5 m after it, not high-passed (a level that drifts after the bump scores here).
    level_after_bump_mm: float | None = None


def _rms(a):
    return float(np.sqrt(np.mean(np.square(a)))) if len(a) else float("nan")


def position_drift_10m(footprint_m: np.ndarray, position_error_m: np.ndarray, window_m: float = 10.0):
    """(cm, m): the largest change of the position error over any window_m of true travel, and the
    true footprint distance where that window starts (0.0 and None for less than window_m)."""
    if footprint_m.size < 3 or footprint_m.max() - footprint_m.min() <= window_m:
        return 0.0, None
    o = np.argsort(footprint_m)
    fx, pe = footprint_m[o], position_error_m[o]
    j = np.searchsorted(fx, fx + window_m)
    ok = np.flatnonzero(j < fx.size)
    change = np.abs(pe[j[ok]] - pe[ok])
    k = int(np.argmax(change))
    return float(change[k]) * 100, float(fx[ok[k]])


def match_truth(prof: dict, truth: dict):
    """(sel, ti): the mask of the valid profile samples that have truth at the same utime, and
    the index of that truth sample for each of them."""
    tu = np.asarray(truth["utime"])
    pu = np.asarray(prof["utime"])
    if tu.size == 0 or pu.size == 0:
        return np.zeros(pu.size, bool), np.zeros(0, int)
    order = np.argsort(tu, kind="stable")
    j = np.searchsorted(tu, pu, sorter=order)
    j = np.minimum(j, tu.size - 1)
    idx = order[j]
    sel = (tu[idx] == pu) & np.asarray(prof["valid"], bool)
    return sel, idx[sel]


def _hp_rms(foot, e, wavelength_m, start, window=None):
    """RMS (mm) of the high-passed error over the body of the drive, and over a window (mm or
    None). Each high-pass is a few arrays the length of the drive at 2 cm: they go when this
    returns, and the RMS is taken on slices of them, so that a long log is scored in the memory
    of one of them."""
    grid, hp = highpass_distance(foot, e, wavelength_m)

    def rms_between(a, b):
        i, j = np.searchsorted(grid, a, side="right"), np.searchsorted(grid, b, side="left")
        part = hp[i:j]
        return float(np.sqrt(np.dot(part, part) / part.size)) * 1e3 if part.size else float("nan")
    if not grid.size:
        return float("nan"), None
    w = rms_between(*window) if window is not None else None
    return rms_between(start, grid[-1] - 1.0), w


def score_laser(prof: dict, truth: dict, sensor_id: str, bump: tuple[float, float] | None = None,
                skip_m: float = 5.0) -> LaserScore:
    sel, ti = match_truth(prof, truth)
    foot = truth["footprint_distance_m"][ti]
    road = truth["road_height_m"][ti]
    err = prof["height_m"][sel] - road
    start = foot.min() + skip_m if foot.size else 0.0
    after_window = (bump[1], bump[1] + 5.0) if bump is not None and foot.size else None
    rms, after = _hp_rms(foot, err, HIGHPASS_WAVELENGTH_M, start, after_window)
    rms_raw, after_raw = _hp_rms(foot, prof["raw_height_m"][sel] - road, HIGHPASS_WAVELENGTH_M, start, after_window)
    rms91, _ = _hp_rms(foot, err, LONG_WAVELENGTH_M, start)
    bump_err = level = None
    if bump is not None and foot.size:
        b0, b1 = bump
        on = (foot >= b0) & (foot <= b1)
        before = (foot > b0 - 1.0) & (foot < b0)
        if on.any() and before.any():
            est = prof["height_m"][sel]
            est_h = est[on].max() - np.median(est[before])
            true_h = road[on].max() - np.median(road[before])
            bump_err = float(abs(est_h - true_h)) * 1e3
        after5 = (foot > b1) & (foot < b1 + 5.0)
        if before.any() and after5.any():
            level = _rms(err[after5] - np.median(err[before])) * 1e3
    pos_err = prof["distance_m"][sel] - foot
    drift, drift_at = position_drift_10m(foot, pos_err)
    return LaserScore(sensor_id, int(prof["utime"].size), float(np.mean(prof["valid"])) if prof["valid"].size else 0.0,
                      rms, rms_raw, after, after_raw, bump_err, drift,
                      float(np.mean(pos_err)) * 100 if pos_err.size else float("nan"), drift_at, rms91, level)


def preview_rms_mm(cells) -> float | None:
    """RMS (mm, 20 m high-passed) of the preview's errors averaged per road cell (logstream.py
    scores each preview against the true road at the same distance ahead of the true front axle).
    The cells are a 1 cm grid: every other one is the high-pass's 2 cm grid, and an empty one
    takes the line between its nearest grid neighbours that have a value."""
    from roadprofile.logstream import PREVIEW_CELL_M
    spacing = HIGHPASS_SPACING_M
    step = int(round(spacing / PREVIEW_CELL_M))
    ext = cells.extent()
    if ext is None or (ext[1] - ext[0]) * PREVIEW_CELL_M < 2 * spacing:
        return None
    sums, c = cells.strided(ext[0], ext[1], step)
    have = c > 0
    if have.sum() < 4:
        return None
    eg = sums / np.maximum(c, 1)
    del sums
    if not have.all():
        k = np.flatnonzero(have)
        gap = np.flatnonzero(~have)
        eg[gap] = np.interp(gap, k, eg[k])
        del k, gap
    del c, have
    hp = _highpass_grid(eg, HIGHPASS_WAVELENGTH_M, spacing)
    del eg
    # The body of the drive: from 5 m after the first cell to 1 m before the last grid point.
    x_step = step * PREVIEW_CELL_M
    a, b = int(np.floor(5.0 / x_step)) + 1, int(np.ceil((hp.size - 1) - 1.0 / x_step))
    return _rms(hp[a:b]) * 1e3


def score_arrays(arrays, bump: tuple[float, float] | None = None) -> dict:
    """The scores of a log read by logstream.stream_log."""
    if not arrays.truth:
        raise ValueError(f"{arrays.path}: no SIM_TRUTH channel: accuracy needs a simulated log")
    if not arrays.profile:
        raise ValueError(f"{arrays.path}: no ROAD_PROFILE channel: replay it through roadprofile-estimator first")
    empty = {k: np.zeros(0, bool if k == "valid" else (np.int64 if k == "utime" else float))
             for k in ("utime", "distance_m", "height_m", "raw_height_m", "heave_m", "pitch_rad", "valid")}
    lasers = {sid: score_laser(arrays.profile.get(sid, empty), t, sid, bump) for sid, t in arrays.truth.items()}
    return dict(lasers=lasers, preview_rms_mm=preview_rms_mm(arrays.preview_cells),
                damaged_at_byte=arrays.damaged_at_byte)


def score_log(path: str, bump: tuple[float, float] | None = None, road=None,
              profile_channel="ROAD_PROFILE", preview_channel="ROAD_PREVIEW") -> dict:
    from roadprofile.logstream import stream_log
    return score_arrays(stream_log(path, profile_channel, preview_channel, road=road), bump)


def format_scores(scores: dict) -> str:
    lines = ["laser     valid  RMS mm  raw RMS  after-bump mm  raw after  bump err mm  pos drift/10m cm  (worst 10 m from)"]
    for s in scores["lasers"].values():
        f = lambda v: "   -  " if v is None else f"{v:7.2f}"  # noqa: E731
        lines.append(f"{s.sensor_id:8s} {100 * s.valid_fraction:5.1f}% {s.rms_mm:7.2f} {s.raw_rms_mm:8.2f}  "
                     f"{f(s.after_bump_rms_mm)}       {f(s.raw_after_bump_rms_mm)}   {f(s.bump_height_error_mm)}"
                     f"       {s.position_drift_10m_cm:6.2f}"
                     + ("" if s.position_drift_worst_at_m is None else f"            {s.position_drift_worst_at_m:7.1f} m"))
    if scores.get("preview_rms_mm") is not None:
        lines.append(f"preview RMS (20 m high-passed): {scores['preview_rms_mm']:.2f} mm")
    return "\n".join(lines)
