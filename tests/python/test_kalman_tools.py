"""The tools with a config whose estimator.mode is kalman: calibration works as with the default
mode (its passes use the complementary mode's offline track, the same numbers), and --offline is
the filter's Rauch-Tung-Striebel smoother: one point per laser sample as causally, and positions
that use the later GPS samples."""

import subprocess
from pathlib import Path

import numpy as np

from roadprofile.lcm_util import lcm_env
from roadprofile.logio import read_log
from roadprofile.scoring import score_log
from test_calibration import TRUE, calibrate, perturbed  # noqa: F401 (a fixture)


def test_calibration_from_a_kalman_config_recovers_the_geometry(bin_dir, sim_log, perturbed, tmp_path):
    config = tmp_path / "kalman.yaml"
    config.write_text(perturbed.read_text().replace("mode: complementary", "mode: kalman", 1))
    assert "mode: kalman" in config.read_text()
    logs = [sim_log(f"cal_ideal{v}", "--road", "bump", "--speed-kph", v, "--ideal", "--seed", "3") for v in ("20", "40")]
    r, res = calibrate(bin_dir, config, logs, tmp_path)
    assert r.returncode == 0, r.stderr
    err = np.abs(np.array(res["solved"][:3]) - TRUE)
    assert np.degrees(err[0]) < 0.01 and err[1] < 0.001 and err[2] < 0.001, err


def _replay(bin_dir, log, out, *flags):
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--mode", "kalman", *flags, "--replay",
                        str(log), "--output", str(out)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 0, r.stderr
    prof = read_log(str(out), {"ROAD_PROFILE"}).channel("ROAD_PROFILE")
    return [(m.sensor_id, m.utime) for m in prof], score_log(str(out), bump=(30.0, 30.35))["lasers"]


def test_offline_in_mode_kalman_smooths_the_whole_drive(bin_dir, sim_log, tmp_path):
    # 30 s at 30 km/h with the bump at 30 m: shorter than two lags, so one backward pass over all
    # of it; with a 5 s lag, batches of 10 s (the points then come from several passes).
    log = sim_log("bump30_long", "--road", "bump", "--speed-kph", "30", "--duration-s", "30", "--bump-at-m", "30")
    causal_points, causal = _replay(bin_dir, log, tmp_path / "c.lcmlog")
    whole_points, whole = _replay(bin_dir, log, tmp_path / "w.lcmlog", "--offline")
    batch_points, batch = _replay(bin_dir, log, tmp_path / "b.lcmlog", "--offline", "--offline-lag-s", "5")
    # One point per laser sample, in each laser's order, as causally.
    assert sorted(whole_points) == sorted(causal_points) == sorted(batch_points)
    for points in (whole_points, batch_points):
        for sid in {p[0] for p in points}:
            t = [u for s, u in points if s == sid]
            assert t == sorted(t)
    for sid, c in causal.items():
        w, b = whole[sid], batch[sid]
        # The GPS samples after an instant tell its speed too: the position error grows less than
        # causally, where only the samples before it count (and where corrections from the later
        # ones are spread over the longest wavelength, so they cannot improve the 10 m windows;
        # the 10-seed bench has offline at half the causal figure, this one drive at 0.7-0.85).
        assert w.position_drift_10m_cm < c.position_drift_10m_cm, (w, c)
        # Heights: no worse than causal (the road map under the wheels is the causal one).
        assert w.rms_mm < 1.1 * c.rms_mm + 0.02 and w.after_bump_rms_mm < 1.1 * c.after_bump_rms_mm + 0.02
        # Batches of two lags: each point smoothed with at least 5 s of later data, which holds
        # nearly all that the whole drive says about it.
        assert abs(b.position_drift_10m_cm - w.position_drift_10m_cm) < 0.1 * w.position_drift_10m_cm + 0.1, (b, w)
        assert abs(b.rms_mm - w.rms_mm) < 0.1 * w.rms_mm + 0.01
        assert w.valid_fraction >= c.valid_fraction


def test_offline_lag_is_checked_in_one_line(bin_dir, sim_log, tmp_path):
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    out = tmp_path / "o.lcmlog"
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--mode", "kalman", "--offline", "--offline-lag-s",
                        "0", "--replay", str(log), "--output", str(out)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "--offline-lag-s" in r.stderr
    assert not out.exists()


def test_a_car_unlike_its_config_brakes_to_a_standstill_and_stands(bin_dir, sim_log, tmp_path):
    # The plant's CG is 10 % higher than the config's: braking at 3 m/s^2 pitches it more than the
    # filter's model, which takes part of it for the gyro's and the x accelerometer's offsets.
    # Standing, the wrong x offset drove the speed backwards at 1.5 m/s with every GPS sample
    # (a magnitude near zero) rejected by its gate. After a second of rejected samples the speed
    # is reset to the GPS: standing, the distance holds.
    from roadprofile.config import default_config_path
    plant = tmp_path / "cg_high.yaml"
    text = Path(default_config_path()).read_text()
    assert "cg_height_m: 0.55 " in text
    plant.write_text(text.replace("cg_height_m: 0.55 ", "cg_height_m: 0.605", 1))
    log = sim_log("brake_cg_high", "--config", str(plant), "--road", "bump", "--speed-kph", "40", "--brake-mps2", "3",
                  "--brake-at-s", "1.5", "--duration-s", "9", "--seed", "1")
    out = tmp_path / "e.lcmlog"
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--mode", "kalman", "--replay", str(log),
                        "--output", str(out)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 0, r.stderr
    prof = [m for m in read_log(str(out), {"ROAD_PROFILE"}).channel("ROAD_PROFILE") if m.sensor_id == "LASER_1"]
    t = np.array([m.utime for m in prof]) * 1e-6
    x = np.array([m.distance_m for m in prof])
    # 40 km/h braking at 3 m/s^2 from 1.5 s stands from 5.2 s: the last 3 s stand.
    standing = t > t[-1] - 3.0
    assert standing.sum() > 500
    moved = x[standing].max() - x[standing].min()
    assert moved < 0.1, f"the distance moved {moved:.2f} m while standing"


def _laser1_with_truth(bin_dir, log, out):
    """LASER_1's points: time (s), published distance, valid, true speed and true footprint."""
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--mode", "kalman", "--replay", str(log),
                        "--output", str(out)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 0, r.stderr
    msgs = read_log(str(out), {"ROAD_PROFILE", "SIM_TRUTH"})
    prof = [m for m in msgs.channel("ROAD_PROFILE") if m.sensor_id == "LASER_1"]
    truth = {m.utime: m for m in msgs.channel("SIM_TRUTH")}
    t = np.array([m.utime for m in prof]) * 1e-6
    speed = np.array([truth[m.utime].speed_mps if m.utime in truth else np.nan for m in prof])
    foot = np.array([truth[m.utime].lasers[0].footprint_distance_m if m.utime in truth else np.nan for m in prof])
    valid = np.array([m.valid for m in prof], bool)
    return t, np.array([m.distance_m for m in prof]), valid, speed, foot


def test_the_published_distance_takes_no_steps(bin_dir, sim_log, tmp_path):
    # Each GPS sample corrects the filter's distance through its correlation with the speed, by
    # up to a few centimetres at once (2.4 cm on this drive, where a laser's samples are 4.2 cm
    # apart). The published distance integrates the filter's speed and takes those corrections
    # over 91.44 m of travel: from one sample to the next (5 ms) its error changes by the
    # speed's error times 5 ms (GPS noise 0.05 m/s: 0.25 mm at 5 sigmas), a share of a
    # correction (10 cm x 4.2 cm / 91.44 m: 0.05 mm) and the footprint's own (the pitch's error
    # times the laser's height).
    log = sim_log("bump30_seed2", "--road", "bump", "--speed-kph", "30", "--bump-at-m", "30", "--seed", "2")
    t, x, valid, v, foot = _laser1_with_truth(bin_dir, log, tmp_path / "e.lcmlog")
    ok = valid & np.isfinite(foot)
    step_error = np.diff(x - foot)[ok[1:] & ok[:-1]]
    worst = np.abs(step_error).max()
    assert worst < 0.3e-3, f"the published distance's error changed by {worst * 1e3:.2f} mm in one step"


def test_standing_the_speed_is_zero_and_the_distance_holds(bin_dir, sim_log, tmp_path):
    # Stop and go: 30 km/h, braking at 3 m/s^2 from 6 s to a stop at 8.8 s, 5 s standing. The GPS
    # reads max(0, v + noise); between two samples that read standing the car stood, and its
    # speed is zero (the zero-velocity update). Without it, the filter's speed stood at
    # 35-40 mm/s on this seed (its pitch 1.3 mrad off after the braking, which the x offset had
    # not taken up), and the distance went on by 17 cm while the car stood.
    log = sim_log("stop_go_seed6", "--road", "bump", "--speed-kph", "30", "--brake-mps2", "3", "--brake-at-s", "6",
                  "--stand-s", "5", "--accel-mps2", "2", "--duration-s", "20", "--seed", "6")
    t, x, _, v, _ = _laser1_with_truth(bin_dir, log, tmp_path / "e.lcmlog")
    standing = (v == 0.0) & (t > t[0] + 9.5) & (t < t[0] + 13.5)
    assert standing.sum() > 500
    moved = x[standing].max() - x[standing].min()
    # A point is published before the GPS sample after it has confirmed the standstill: its
    # step's speed is the filter's prediction from the last confirmed one, off by what the x
    # offset has not taken up yet and by the readings of noise above the receiver's sigma (16 %
    # of them, standing), which the filter fuses as a speed. 6 mm over these 4 s.
    assert moved < 0.01, f"the distance moved {moved * 100:.1f} cm while standing"
