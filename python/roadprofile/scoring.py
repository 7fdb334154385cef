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

from roadprofile.logio import profile_arrays, read_log, truth_arrays

HIGHPASS_WAVELENGTH_M = 20.0
# Road profilers and ISO 8608 use wavelengths up to 300 ft (0.011 cycles/m): the long-wave band.
LONG_WAVELENGTH_M = 91.44


def highpass_distance(x_m: np.ndarray, e: np.ndarray, wavelength_m: float = HIGHPASS_WAVELENGTH_M,
                      spacing_m: float = 0.02):
    """High-pass e(x) in the distance domain; returns (grid, filtered) on a uniform grid."""
    if x_m.size == 0:
        return x_m, e
    order = np.argsort(x_m)
    x, e = x_m[order], e[order]
    keep = np.concatenate([[True], np.diff(x) > 1e-9])
    x, e = x[keep], e[keep]
    if x.size < 4 or x[-1] - x[0] < 2 * spacing_m:
        return x, e - np.mean(e) if e.size else e
    grid = np.arange(x[0], x[-1], spacing_m)
    eg = np.interp(grid, x, e)
    sos = signal.butter(4, 1.0 / wavelength_m, "highpass", fs=1.0 / spacing_m, output="sos")
    pad = min(eg.size - 1, int(3 * wavelength_m / spacing_m))
    # Odd padding (point reflection about the end sample) continues the error's slope past the
    # ends, so that a slow drift (a wavelength far above the cut) scores as nothing; even padding
    # would fold it into a kink at each end and score the kink as short-wave error.
    return grid, signal.sosfiltfilt(sos, eg, padtype="odd", padlen=pad)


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
    t_index = {u: i for i, u in enumerate(truth["utime"])}
    sel = np.array([u in t_index for u in prof["utime"]], bool) & prof["valid"]
    return sel, np.array([t_index[u] for u in prof["utime"][sel]], int)


def score_laser(prof: dict, truth: dict, sensor_id: str, bump: tuple[float, float] | None = None,
                skip_m: float = 5.0) -> LaserScore:
    sel, ti = match_truth(prof, truth)
    foot = truth["footprint_distance_m"][ti]
    road = truth["road_height_m"][ti]
    err = prof["height_m"][sel] - road
    raw_err = prof["raw_height_m"][sel] - road
    pos_err = prof["distance_m"][sel] - foot
    start = foot.min() + skip_m if foot.size else 0.0
    grid, hp = highpass_distance(foot, err)
    _, hp_raw = highpass_distance(foot, raw_err)
    body = (grid > start) & (grid < grid.max() - 1.0) if grid.size else np.zeros(0, bool)
    after = after_raw = bump_err = None
    if bump is not None and foot.size:
        b0, b1 = bump
        m = (grid > b1) & (grid < b1 + 5.0)
        after, after_raw = _rms(hp[m]) * 1e3, _rms(hp_raw[m]) * 1e3
        on = (foot >= b0) & (foot <= b1)
        base = (foot > b0 - 1.0) & (foot < b0)
        if on.any() and base.any():
            est = prof["height_m"][sel]
            est_h = est[on].max() - np.median(est[base])
            true_h = road[on].max() - np.median(road[base])
            bump_err = abs(est_h - true_h) * 1e3
    drift, drift_at = position_drift_10m(foot, pos_err)
    grid91, hp91 = highpass_distance(foot, err, LONG_WAVELENGTH_M)
    body91 = (grid91 > start) & (grid91 < grid91.max() - 1.0) if grid91.size else np.zeros(0, bool)
    level = None
    if bump is not None and foot.size:
        b0, b1 = bump
        before = (foot > b0 - 1.0) & (foot < b0)
        after5 = (foot > b1) & (foot < b1 + 5.0)
        if before.any() and after5.any():
            level = _rms(err[after5] - np.median(err[before])) * 1e3
    return LaserScore(sensor_id, int(prof["utime"].size), float(np.mean(prof["valid"])) if prof["valid"].size else 0.0,
                      _rms(hp[body]) * 1e3, _rms(hp_raw[body]) * 1e3, after, after_raw, bump_err, drift,
                      float(np.mean(pos_err)) * 100 if pos_err.size else float("nan"), drift_at,
                      _rms(hp91[body91]) * 1e3, level)


def score_preview(previews, truth_msgs, road=None) -> float | None:
    """RMS (mm, 20 m high-passed) of the preview's predicted heights for road points ahead of the
    front axle, against the true road at the same distance ahead of the true front axle."""
    if not previews or not truth_msgs:
        return None
    t_index = {m.utime: m for m in truth_msgs}
    if road is None:
        pts = sorted((l.footprint_distance_m, l.road_height_m) for m in truth_msgs for l in m.lasers)
        px, pz = np.array(pts).T
        road = lambda x: np.interp(x, px, pz)  # noqa: E731
    xs, es = [], []
    for p in previews:
        t = t_index.get(p.utime)
        if t is None or p.num_points == 0:
            continue
        valid = np.array(p.valid, bool)
        if not valid.any():
            continue
        ahead = np.arange(p.num_points) * p.spacing_m
        x_true = t.front_axle_distance_m + ahead[valid]
        xs.append(x_true)
        es.append(np.array(p.height_m)[valid] - road(x_true))
    if not xs:
        return None
    x, e = np.concatenate(xs), np.concatenate(es)
    # Average the predictions for each road cell, then high-pass as for the profile.
    cell = np.round(x / 0.01).astype(np.int64)
    uniq, inv = np.unique(cell, return_inverse=True)
    mean_e = np.bincount(inv, e) / np.bincount(inv)
    grid, hp = highpass_distance(uniq * 0.01, mean_e)
    body = (grid > grid.min() + 5.0) & (grid < grid.max() - 1.0)
    return _rms(hp[body]) * 1e3


def score_log(path: str, bump: tuple[float, float] | None = None, road=None,
              profile_channel="ROAD_PROFILE", preview_channel="ROAD_PREVIEW") -> dict:
    log = read_log(path, {profile_channel, preview_channel, "SIM_TRUTH"})
    truth = log.channel("SIM_TRUTH")
    prof = log.channel(profile_channel)
    if not truth:
        raise ValueError(f"{path}: no SIM_TRUTH channel: accuracy needs a simulated log")
    if not prof:
        raise ValueError(f"{path}: no {profile_channel} channel: replay it through roadprofile-estimator first")
    ids = [l.sensor_id for l in truth[0].lasers]
    lasers = {sid: score_laser(profile_arrays(prof, sid), truth_arrays(truth, sid), sid, bump) for sid in ids}
    return dict(lasers=lasers, preview_rms_mm=score_preview(log.channel(preview_channel), truth, road),
                damaged_at_byte=log.damaged_at_byte)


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
