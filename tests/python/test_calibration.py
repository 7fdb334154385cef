"""roadprofile-calibrate on simulated passes over the bump: recovers laser 2's geometry from a
start 3 degrees and 5 cm off, reports honest uncertainties, makes the profile as good as the true
geometry does, and refuses (exit 2, one line) what it cannot calibrate on.

Issue #5's targets: with realistic noise 0.2 deg / 5 mm / 1 mm (median; the benchmark runs 50
seeds and prints the table, the suite 3); with ideal sensors 0.01 deg / 1 mm.
"""

import json
import subprocess
import sys

import lcm
import numpy as np
import pytest

from plant_helpers import imu_pitched_plant_config
from roadprofile.lcm_util import decode_any, lcm_env

TRUE = np.array([np.radians(19.6), 0.61, 0.45])


@pytest.fixture(scope="module")
def perturbed(tmp_path_factory, root):
    from roadprofile.bench.calibration import perturbed_config
    p = tmp_path_factory.mktemp("cfg") / "perturbed.yaml"
    p.write_text(perturbed_config((root / "config" / "paper_halfcar.yaml").read_text(), 3.0, 0.05))
    return p


def calibrate(bin_dir, config, logs, tmp_path, *extra):
    out = tmp_path / "cal.json"
    r = subprocess.run([str(bin_dir / "roadprofile-calibrate"), "--quiet", "--config", str(config), "--output",
                        str(tmp_path / "calibrated.yaml"), "--json", str(out), *extra, *map(str, logs)],
                       capture_output=True, text=True, env=lcm_env())
    return r, (json.loads(out.read_text()) if r.returncode == 0 else None)


def test_ideal_sensors_recover_the_true_geometry(bin_dir, sim_log, perturbed, tmp_path):
    logs = [sim_log(f"cal_ideal{v}", "--road", "bump", "--speed-kph", v, "--ideal", "--seed", "3") for v in ("20", "40")]
    r, res = calibrate(bin_dir, perturbed, logs, tmp_path)
    assert r.returncode == 0, r.stderr
    err = np.abs(np.array(res["solved"][:3]) - TRUE)
    assert np.degrees(err[0]) < 0.01 and err[1] < 0.001 and err[2] < 0.001, err
    assert res["rms_after_mm"] < 0.1 < 5 < res["rms_before_mm"]
    assert res["time_offset_solved"] and abs(res["solved"][3]) < 0.002


def test_the_kalman_filters_smoother_as_the_body_estimate_recovers_the_true_geometry(bin_dir, sim_log, perturbed, tmp_path):
    # --body-estimate kalman: laser 2 observed only, each of its samples with the smoothed state
    # (heave, pitch, their rates, the axle's position) at its instant. With ideal sensors that
    # state is the plant's, and the solve lands on the truth.
    logs = [sim_log(f"cal_ideal{v}", "--road", "bump", "--speed-kph", v, "--ideal", "--seed", "3") for v in ("20", "40")]
    r, res = calibrate(bin_dir, perturbed, logs, tmp_path, "--body-estimate", "kalman")
    assert r.returncode == 0, r.stderr
    err = np.abs(np.array(res["solved"][:3]) - TRUE)
    assert np.degrees(err[0]) < 0.03 and err[1] < 0.001 and err[2] < 0.001, err
    assert res["rms_after_mm"] < 0.1 < 5 < res["rms_before_mm"]


def test_noisy_two_pass_calibration_and_its_uncertainty(bin_dir, sim_log, perturbed, tmp_path):
    errs, inside = [], []
    for seed in ("31", "32", "33"):
        logs = [sim_log(f"cal{v}_{seed}", "--road", "bump", "--speed-kph", v, "--seed", seed) for v in ("20", "40")]
        r, res = calibrate(bin_dir, perturbed, logs, tmp_path)
        assert r.returncode == 0, r.stderr
        e = np.abs(np.array(res["solved"][:3]) - TRUE)
        errs.append(e)
        inside.append(e <= 3 * np.array(res["sigma"][:3]) + 1e-9)
    med = np.median(errs, axis=0)
    assert med[1] < 0.005 and med[2] < 0.001, med        # position and height: the targets
    assert np.degrees(med[0]) < 0.2, med                  # angle: the target
    assert np.mean(inside) >= 2 / 3


def test_profile_with_the_calibrated_config_is_as_good_as_with_the_true_one(bin_dir, sim_log, perturbed, tmp_path, root):
    logs = [sim_log(f"cal{v}_31", "--road", "bump", "--speed-kph", v, "--seed", "31") for v in ("20", "40")]
    r, _ = calibrate(bin_dir, perturbed, logs, tmp_path)
    assert r.returncode == 0
    from roadprofile.bench.calibration import laser2_rms
    true = laser2_rms(tmp_path, root / "config" / "paper_halfcar.yaml", logs[1])
    cal = laser2_rms(tmp_path, tmp_path / "calibrated.yaml", logs[1])
    bad = laser2_rms(tmp_path, perturbed, logs[1])
    assert cal <= 1.1 * true
    assert bad > 1.5 * cal


def test_calibrated_config_loads_and_records_the_solution(bin_dir, sim_log, perturbed, tmp_path):
    from roadprofile import _core
    logs = [sim_log(f"cal{v}_31", "--road", "bump", "--speed-kph", v, "--seed", "31") for v in ("20", "40")]
    r, res = calibrate(bin_dir, perturbed, logs, tmp_path)
    cfg = _core.read_yaml(str(tmp_path / "calibrated.yaml"))
    _core.validate_config(str(tmp_path / "calibrated.yaml"))
    l2 = cfg["lasers"][1]
    assert l2["beam_angle_from_vertical_deg"] == pytest.approx(np.degrees(res["solved"][0]), abs=1e-6)
    assert l2["beam_angle_sigma_deg"] == pytest.approx(np.degrees(res["sigma"][0]), rel=1e-3)
    assert "Calibrated by roadprofile-calibrate" in (tmp_path / "calibrated.yaml").read_text()


def test_the_calibrated_config_carries_the_imus_mounting_pitch_as_x_accelerometer_offset(bin_dir, root, perturbed,
                                                                                        tmp_path):
    # GIVEN: the same two passes (same seed: the same sensor biases) with the plant's IMU level,
    # and pitched 1 deg nose down on its mount
    from roadprofile import _core
    offsets = []
    for deg in (0.0, 1.0):
        plant = imu_pitched_plant_config(root, tmp_path, deg)
        logs = []
        for v in ("20", "40"):
            logs.append(tmp_path / f"mis{deg}_{v}.lcmlog")
            subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(plant), "--output",
                            str(logs[-1]), "--road", "bump", "--speed-kph", v, "--seed", "3"], check=True)
        out = tmp_path / f"cal{deg}"
        out.mkdir()
        r, _ = calibrate(bin_dir, perturbed, logs, out)
        assert r.returncode == 0, r.stderr
        assert "x accelerometer offset:" in r.stdout
        offsets.append(_core.read_yaml(str(out / "calibrated.yaml"))["estimator"]["accel_x_offset_mps2"])
    # THEN: the offsets differ by -g sin(1 deg) = -0.171 m/s^2 (the speed filters' estimates at the
    # end of each pass: to about 0.01)
    assert offsets[1] - offsets[0] == pytest.approx(-9.80665 * np.sin(np.radians(1.0)), abs=0.02)


def test_one_pass_holds_the_time_offset_and_says_so(bin_dir, sim_log, perturbed, tmp_path):
    logs = [sim_log("cal20_31", "--road", "bump", "--speed-kph", "20", "--seed", "31")]
    r = subprocess.run([str(bin_dir / "roadprofile-calibrate"), "--config", str(perturbed), "--output",
                        str(tmp_path / "c.yaml"), *map(str, logs)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 0
    assert "held at the config value" in r.stdout


def _rewrite(src, dst, fn):
    w = lcm.EventLog(str(dst), "w", overwrite=True)
    for e in lcm.EventLog(str(src), "r"):
        data = fn(e)
        if data is not None:
            w.write_event(e.timestamp, e.channel, data)
    w.close()


def test_refusals_give_one_line_and_exit_code_2(bin_dir, sim_log, perturbed, tmp_path):
    def refused(logs):
        r = subprocess.run([str(bin_dir / "roadprofile-calibrate"), "--quiet", "--config", str(perturbed),
                            "--output", str(tmp_path / "x.yaml"), *map(str, logs)],
                           capture_output=True, text=True, env=lcm_env())
        lines = [l for l in r.stderr.splitlines() if "refused" in l]
        assert r.returncode == 2 and len(lines) == 1, r.stderr
        return lines[0]
    flat = sim_log("cal_flat", "--road", "flat", "--speed-kph", "30", "--duration-s", "6")
    assert "no bump seen by laser 1" in refused([flat])
    standing = sim_log("cal_standing", "--road", "bump", "--speed-kph", "0", "--duration-s", "4")
    assert "did not move" in refused([standing])
    log = sim_log("cal20_31", "--road", "bump", "--speed-kph", "20", "--seed", "31")
    dead = tmp_path / "dead.lcmlog"

    def kill_laser2(e):
        if e.channel != "LASER_2":
            return e.data
        m = decode_any(e.data)
        m.valid = False
        return m.encode()
    _rewrite(log, dead, kill_laser2)
    assert "laser 2 has too few valid samples" in refused([dead])
    cut = tmp_path / "cut.lcmlog"
    data = log.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.4)])  # ends before the bump
    assert "no bump" in refused([cut])
    assert "cannot open" in refused([tmp_path / "missing.lcmlog"])


def _start(root, tmp_path, imu_pitch_deg, seed, *road):
    """A log of a start: the plant's IMU pitched on its mount, the car standing, then 2 m/s^2 to
    30 km/h (by default 3 s standing on flat road, 12 s in all)."""
    plant = imu_pitched_plant_config(root, tmp_path, imu_pitch_deg)
    log = tmp_path / "start.lcmlog"
    args = list(road) or ["--road", "flat", "--brake-at-s", "3", "--duration-s", "12"]
    subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(plant), "--output", str(log),
                    "--speed-kph", "0", "--accel-mps2", "2", "--to-kph", "30", "--seed", str(seed), *args], check=True)
    return log


def test_the_imus_mounting_pitch_is_found_from_a_start_and_the_estimator_uses_it(bin_dir, root, tmp_path):
    # GIVEN: the plant's IMU pitched 1.5 deg nose down on its mount; the car stands 10 s, then
    # accelerates at 2 m/s^2 to 30 km/h over an ISO C road; the config says 0
    from roadprofile import _core
    log = _start(root, tmp_path, 1.5, 5, "--road", "iso-C", "--road-length-m", "150", "--brake-at-s", "10")
    # WHEN: the IMU is calibrated
    r, j = calibrate(bin_dir, root / "config" / "paper_halfcar.yaml", [log], tmp_path, "--imu")
    # THEN: the pitch within 3 of its sigmas and within the 0.05 deg (the sigma is about
    # 0.035 deg: the z axis against the corners over the 4 s of acceleration), and the config has it
    assert r.returncode == 0, r.stderr
    err_deg, sigma_deg = np.degrees(j["imu_pitch_rad"]) - 1.5, np.degrees(j["imu_pitch_sigma_rad"])
    assert abs(err_deg) <= 3 * sigma_deg and abs(err_deg) < 0.05, (err_deg, sigma_deg)
    assert 0.01 < sigma_deg < 0.06
    assert j["standstill_s"] > 8.0
    cfg = _core.read_yaml(str(tmp_path / "calibrated.yaml"))
    assert cfg["sensors"]["imu_pitch_deg"] == pytest.approx(np.degrees(j["imu_pitch_rad"]), abs=1e-6)
    # The x offset in body axes is the sensor's own zero-g offset now (the plant draws it with
    # 0.05 m/s^2 of spread), not g sin(1.5 deg) = 0.257 more
    assert abs(cfg["estimator"]["accel_x_offset_mps2"]) < 0.2
    _core.validate_config(str(tmp_path / "calibrated.yaml"))


def test_imu_calibration_refuses_a_drive_at_a_steady_speed(bin_dir, root, sim_log, tmp_path):
    # A drive at one speed: the IMU's x axis hardly varies, and its pitch cannot be told
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    r, _ = calibrate(bin_dir, root / "config" / "paper_halfcar.yaml", [log], tmp_path, "--imu")
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "longitudinal acceleration" in lines[0], r.stderr
    assert not (tmp_path / "calibrated.yaml").exists()
    # and a laser calibration's flag with --imu: one line, exit 2, nothing written
    r, _ = calibrate(bin_dir, root / "config" / "paper_halfcar.yaml", [log], tmp_path, "--imu", "--laser", "LASER_2")
    assert r.returncode == 2 and "--laser" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "calibrated.yaml").exists()


def test_the_imu_calibrations_readings_are_plotted(bin_dir, root, tmp_path):
    # GIVEN: the readings an IMU calibration fitted (--csv), of a start with the IMU pitched 1 deg
    log = _start(root, tmp_path, 1.0, 2)
    csv = tmp_path / "imu.csv"
    r, j = calibrate(bin_dir, root / "config" / "paper_halfcar.yaml", [log], tmp_path, "--imu", "--csv", str(csv))
    assert r.returncode == 0, r.stderr
    rows = np.genfromtxt(csv, delimiter=",", names=True)
    # THEN: the readings' slope (z less the corners and the drift, against x) is the solved pitch
    y = rows["z_less_corners_mps2"] - rows["offsets_difference_mps2"]
    assert np.polyfit(rows["imu_x_mps2"], y, 1)[0] == pytest.approx(j["imu_pitch_rad"], abs=2e-4)
    # WHEN/THEN: the plot is made from them
    png = tmp_path / "imu.png"
    p = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot-calibration", str(csv), "-o", str(png)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 20_000


def _corners_half_a_period_later(log, dst):
    """dst: log with the corner accelerometers sampling half a period (2.5 ms) after the IMU
    (another node, its own phase): each corner message stamped 2.5 ms later, with the readings of
    that instant (the mean of the two around it; the last one dropped)."""
    events = list(lcm.EventLog(str(log), "r"))
    corners = [i for i, ev in enumerate(events) if ev.channel == "CORNER_ACCEL"]
    order = {i: k for k, i in enumerate(corners)}
    out = lcm.EventLog(str(dst), "w", overwrite=True)
    for i, ev in enumerate(events):
        data = ev.data
        if ev.channel == "CORNER_ACCEL":
            k = order[i]
            if k + 1 == len(corners):
                continue
            m, after = decode_any(data), decode_any(events[corners[k + 1]].data)
            m.utime += 2500
            m.body_mps2 = [0.5 * (a + b) for a, b in zip(m.body_mps2, after.body_mps2)]
            m.wheel_mps2 = [0.5 * (a + b) for a, b in zip(m.wheel_mps2, after.wheel_mps2)]
            data = m.encode()
        out.write_event(ev.timestamp, ev.channel, data)
    out.close()
    return dst


def test_the_imu_calibration_takes_corners_that_sample_between_the_imus_instants(bin_dir, root, tmp_path):
    # GIVEN: a start with the IMU pitched 1.5 deg, and the same log with the corner accelerometers
    # sampling half a period later (another node, its own phase)
    log = _start(root, tmp_path, 1.5, 4)
    shifted = _corners_half_a_period_later(log, tmp_path / "shifted.lcmlog")
    cfg = root / "config" / "paper_halfcar.yaml"
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    r0, j0 = calibrate(bin_dir, cfg, [log], tmp_path / "a", "--imu")
    r1, j1 = calibrate(bin_dir, cfg, [shifted], tmp_path / "b", "--imu")
    # THEN: both calibrate, to the same pitch within its sigma (the corners interpolated to the
    # IMU's instants, as the estimator takes them)
    assert r0.returncode == 0 and r1.returncode == 0, (r0.stderr, r1.stderr)
    assert abs(j1["imu_pitch_rad"] - j0["imu_pitch_rad"]) < j0["imu_pitch_sigma_rad"]
    assert abs(np.degrees(j1["imu_pitch_rad"]) - 1.5) < 3 * np.degrees(j1["imu_pitch_sigma_rad"])


# Another car: every parameter the identification fits 10-20 % off the config's.
OTHER_CAR = {"pitch_inertia_kgm2": 1.15, "cg_to_front_axle_m": 0.9, "front_suspension_stiffness_npm": 1.15,
             "rear_suspension_stiffness_npm": 0.85, "front_suspension_damping_nspm": 1.2,
             "rear_suspension_damping_nspm": 0.85, "cg_height_m": 1.15, "tyre_stiffness_npm": 1.12}


@pytest.fixture(scope="module")
def other_car_drives(root, tmp_path_factory):
    """The other car's config, and two of its drives: 150 m of ISO C at 40 km/h, and 150 m at
    50 km/h braking at 3 m/s^2 to 10 km/h."""
    from roadprofile.bench.vehicle_identification import scaled_config
    tmp = tmp_path_factory.mktemp("car")
    car = tmp / "car.yaml"
    car.write_text(scaled_config((root / "config" / "paper_halfcar.yaml").read_text(), OTHER_CAR))
    drives = [["--speed-kph", "40"], ["--speed-kph", "50", "--brake-mps2", "3", "--brake-at-s", "4", "--to-kph", "10"]]
    logs = []
    for i, args in enumerate(drives):
        logs.append(tmp / f"drive{i}.lcmlog")
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(car), "--output",
                        str(logs[-1]), "--seed", str(40 + i), "--road", "iso-C", "--road-length-m", "150", *args],
                       check=True)
    return car, logs


def test_the_cars_own_model_is_identified_from_its_drives(bin_dir, root, other_car_drives, tmp_path):
    # GIVEN: two drives of a car 10-20 % off the config in every parameter the data determine
    from roadprofile import _core
    car, logs = other_car_drives
    nominal = root / "config" / "paper_halfcar.yaml"
    # WHEN: its model is identified from the nominal config
    csv = tmp_path / "vehicle.csv"
    r, j = calibrate(bin_dir, nominal, logs, tmp_path, "--vehicle", "--csv", str(csv))
    assert r.returncode == 0, r.stderr
    # THEN: each value within 3 % of the car's (the issue asks 10 %), all determined, and the
    # calibrated config holds them and loads
    true = _core.read_yaml(str(car))["vehicle"]
    cfg = _core.read_yaml(str(tmp_path / "calibrated.yaml"))["vehicle"]
    for key, solved, determined in zip(j["keys"], j["solved"], j["determined"]):
        assert determined, key
        assert solved == pytest.approx(true[key], rel=0.03), key
        assert cfg[key] == pytest.approx(solved, rel=1e-5), key
    assert cfg["body_mass_kg"] == true["body_mass_kg"]  # not fitted: the scale of the rest
    _core.validate_config(str(tmp_path / "calibrated.yaml"))
    # The model fitted moves the body as the accelerometers saw it, better than the config's
    rms = dict(zip(j["channels"], zip(j["rms_before"], j["rms_after"])))
    assert rms["body_front_mps2"][1] < 0.7 * rms["body_front_mps2"][0]
    assert rms["gyro_radps"][1] < 0.7 * rms["gyro_radps"][0]
    assert j["solve_s"] < 5.0
    # The summary names what is not fitted, and the plot of what was compared is made
    assert "not fitted: body_mass_kg" in r.stdout
    png = tmp_path / "vehicle.png"
    p = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot-calibration", str(csv), "-o", str(png)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 20_000


def test_the_car_identification_refuses_too_little_driving_and_the_imus_flag(bin_dir, root, sim_log, tmp_path):
    nominal = root / "config" / "paper_halfcar.yaml"
    short = sim_log("bump30_short", "--road", "bump", "--speed-kph", "30", "--duration-s", "6")
    r, _ = calibrate(bin_dir, nominal, [short], tmp_path, "--vehicle")
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "s of driving with both wheels on laser 1's road" in lines[0], r.stderr
    assert not (tmp_path / "calibrated.yaml").exists()
    r, _ = calibrate(bin_dir, nominal, [short], tmp_path, "--vehicle", "--imu")
    assert r.returncode == 2 and not (tmp_path / "calibrated.yaml").exists()


def test_the_car_identification_takes_corners_that_sample_between_the_imus_instants(bin_dir, root, other_car_drives,
                                                                                    tmp_path):
    # GIVEN: one drive of the other car, and the same drive with the corner accelerometers
    # sampling half a period later (another node, its own phase)
    _, logs = other_car_drives
    shifted = _corners_half_a_period_later(logs[0], tmp_path / "shifted.lcmlog")
    nominal = root / "config" / "paper_halfcar.yaml"
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    r0, j0 = calibrate(bin_dir, nominal, [logs[0]], tmp_path / "a", "--vehicle")
    r1, j1 = calibrate(bin_dir, nominal, [shifted], tmp_path / "b", "--vehicle")
    # THEN: both identify the car within 3 % of its values, from as many instants (the corners
    # interpolated to the IMU's instants lose a little of their highest frequencies)
    from roadprofile import _core
    assert r0.returncode == 0 and r1.returncode == 0, (r0.stderr, r1.stderr)
    assert j1["samples"] > 0.95 * j0["samples"]
    true = _core.read_yaml(str(other_car_drives[0]))["vehicle"]
    for j in (j0, j1):
        for key, solved, determined in zip(j["keys"], j["solved"], j["determined"]):
            if determined:
                assert solved == pytest.approx(true[key], rel=0.03), key


def test_calibrations_take_a_log_whose_sensors_arrived_late_as_they_were_measured(bin_dir, root, sim_log, perturbed,
                                                                                   other_car_drives, tmp_path):
    # GIVEN: calibration drives as a car's sensor network delivers them (each channel delayed by
    # its own exponential latency of mean 20 ms, capped at 150 ms, each keeping its order), and
    # the same drives in order
    from roadprofile.sim.network_latency import delay_log
    _, car_logs = other_car_drives
    bump_logs = [sim_log(f"cal{v}_31", "--road", "bump", "--speed-kph", v, "--seed", "31") for v in ("20", "40")]
    late = []
    for i, log in enumerate(car_logs + bump_logs):
        late.append(tmp_path / f"late{i}.lcmlog")
        delay_log(str(log), str(late[-1]), seed=i)
    for name in ("a", "b", "c", "d"):
        (tmp_path / name).mkdir()
    # WHEN: both are calibrated, the laser and the car's model
    nominal = root / "config" / "paper_halfcar.yaml"
    runs = [calibrate(bin_dir, perturbed, bump_logs, tmp_path / "a"), calibrate(bin_dir, perturbed, late[2:], tmp_path / "b"),
            calibrate(bin_dir, nominal, car_logs, tmp_path / "c", "--vehicle"),
            calibrate(bin_dir, nominal, late[:2], tmp_path / "d", "--vehicle")]
    # THEN: the late logs give what the ordered ones give (the calibration orders each log's
    # messages by their instant: nothing is lost to the order they came in)
    for r, _ in runs:
        assert r.returncode == 0, r.stderr
    (_, a), (_, b), (_, c), (_, d) = runs
    assert np.all(np.abs(np.array(b["solved"][:3]) - a["solved"][:3]) <= 0.1 * np.array(a["sigma"][:3])), (a, b)
    assert d["samples"] >= 0.999 * c["samples"]
    for key, x, y in zip(c["keys"], c["solved"], d["solved"]):
        assert y == pytest.approx(x, rel=0.005), key
