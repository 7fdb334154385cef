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
        # The GPS samples after an instant tell its speed too: the position error grows much less.
        assert w.position_drift_10m_cm < 0.5 * c.position_drift_10m_cm, (w, c)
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
