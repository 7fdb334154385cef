"""The one-pass reader (logstream.py) that `roadprofile plot` and the scorer use: the same scores as
from the decoded messages, the figures and the statistics of a log without truth, a distance range."""

from __future__ import annotations

import subprocess
import sys

import lcm
import numpy as np
import pytest

from roadprofile.lcm_util import lcm_env
from roadprofile.logio import profile_arrays, read_log, truth_arrays
from roadprofile.logstream import stream_log
from roadprofile.scoring import _rms, highpass_distance, score_arrays, score_laser


def preview_rms_from_messages(previews, truth_msgs):
    """The preview's score computed from every decoded message at once (the reference)."""
    t_index = {m.utime: m for m in truth_msgs}
    pts = sorted((l.footprint_distance_m, l.road_height_m) for m in truth_msgs for l in m.lasers)
    px, pz = np.array(pts).T
    xs, es = [], []
    for p in previews:
        t = t_index.get(p.utime)
        valid = np.array(p.valid, bool)
        if t is None or not valid.any():
            continue
        x_true = t.front_axle_distance_m + (np.arange(p.num_points) * p.spacing_m)[valid]
        xs.append(x_true)
        es.append(np.array(p.height_m)[valid] - np.interp(x_true, px, pz))
    x, e = np.concatenate(xs), np.concatenate(es)
    cell = np.round(x / 0.01).astype(np.int64)
    uniq, inv = np.unique(cell, return_inverse=True)
    grid, hp = highpass_distance(uniq * 0.01, np.bincount(inv, e) / np.bincount(inv))
    body = (grid > grid.min() + 5.0) & (grid < grid.max() - 1.0)
    return _rms(hp[body]) * 1e3


@pytest.fixture(scope="module")
def estimated(bin_dir, sim_log, tmp_path_factory):
    log = sim_log("iso_c_100", "--road", "iso-C", "--road-length-m", "150", "--speed-kph", "50", "--seed", "4")
    out = tmp_path_factory.mktemp("ls") / "est.lcmlog"
    subprocess.run([str(bin_dir / "roadprofile-estimator"), "-q", "--replay", str(log), "-o", str(out)], check=True,
                   env=lcm_env())
    return out


def test_the_streamed_scores_are_those_of_the_decoded_messages(estimated):
    msgs = read_log(str(estimated), {"ROAD_PROFILE", "ROAD_PREVIEW", "SIM_TRUTH"})
    arrays = stream_log(str(estimated))
    s = score_arrays(arrays)
    for sid in ("LASER_1", "LASER_2"):
        ref = score_laser(profile_arrays(msgs.channel("ROAD_PROFILE"), sid), truth_arrays(msgs.channel("SIM_TRUTH"), sid),
                          sid)
        got = s["lasers"][sid]
        # Heights are kept in 32 bits (0.1 um at these values): the same to a micrometre.
        for k in ("rms_mm", "raw_rms_mm", "position_drift_10m_cm", "rms_91m_mm"):
            assert getattr(got, k) == pytest.approx(getattr(ref, k), rel=1e-5, abs=1e-4), k
        assert got.samples == ref.samples and got.valid_fraction == ref.valid_fraction
    ref_preview = preview_rms_from_messages(msgs.channel("ROAD_PREVIEW"), msgs.channel("SIM_TRUTH"))
    assert s["preview_rms_mm"] == pytest.approx(ref_preview, rel=1e-4)


def test_a_distance_range_keeps_only_that_road(estimated):
    a = stream_log(str(estimated), from_m=40.0, to_m=90.0)
    for p in a.profile.values():
        assert p["distance_m"].min() >= 40.0 and p["distance_m"].max() <= 90.0 and p["utime"].size > 500
    for t in a.truth.values():
        assert t["footprint_distance_m"].min() >= 40.0 and t["footprint_distance_m"].max() <= 90.0
    whole = stream_log(str(estimated))
    assert all(a.profile[s]["utime"].size < 0.5 * whole.profile[s]["utime"].size for s in a.profile)


def test_plot_of_a_log_without_truth_prints_what_it_can(estimated, tmp_path):
    # The same drive as a car would record it: no SIM_TRUTH.
    real = tmp_path / "car.lcmlog"
    w = lcm.EventLog(str(real), "w", overwrite=True)
    for e in lcm.EventLog(str(estimated), "r"):
        if e.channel != "SIM_TRUTH":
            w.write_event(e.timestamp, e.channel, e.data)
    w.close()
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", str(real), "-o", str(tmp_path / "f"),
                        "--from-m", "20"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = {line.split()[0]: line.split() for line in r.stdout.splitlines() if line.startswith("LASER_")}
    assert set(rows) == {"LASER_1", "LASER_2"}
    for sid, cols in rows.items():
        valid = float(cols[2].rstrip("%"))
        raw, comp = float(cols[3]), float(cols[4])
        # The compensation takes the body's motion out: the compensated profile is smoother than
        # the raw signal on this road, by far.
        assert valid > 95 and comp < 0.7 * raw, cols
    assert "IMU 200.0 Hz" in r.stdout
    assert (tmp_path / "f" / "profile_vs_distance.png").stat().st_size > 20000
