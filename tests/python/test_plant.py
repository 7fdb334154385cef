"""The simulated plant against physics: statics, modes, the paper's bump, lift-off, integration
accuracy, road spectra, sensor noise, determinism, and the LCM packers."""

import random
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from plant_helpers import make_plant, run_all

ALPHA2 = np.radians(19.6)


def test_static_equilibrium_on_a_flat_road():
    # GIVEN: a flat road, ideal sensors, the car standing still
    cfg, _, plant = make_plant("--road", "flat", "--speed-kph", "0", "--ideal")
    out = run_all(plant, 2.0)
    # THEN: no motion at all, laser 1 reads the mount height and laser 2 h / cos(19.6 deg)
    assert np.max(np.abs(out["heave_m"])) < 1e-12
    assert np.max(np.abs(out["pitch_rad"])) < 1e-12
    np.testing.assert_allclose(out["lasers"][0]["distance_m"], 0.45, atol=1e-12)
    np.testing.assert_allclose(out["lasers"][1]["distance_m"], 0.45 / np.cos(ALPHA2), atol=1e-12)
    # laser 2's footprint lies h tan(alpha) ahead of its mount (0.61 m ahead of the front axle)
    np.testing.assert_allclose(out["lasers"][1]["footprint_distance_m"], 0.61 + 0.45 * np.tan(ALPHA2), atol=1e-12)
    # the IMU reads +g on z at rest
    np.testing.assert_allclose(out["imu_accel_mps2"][:, 2], 9.80665, atol=1e-12)


def test_free_response_frequencies_match_the_linear_model_eigenvalues():
    cfg, _, plant = make_plant("--road", "flat", "--speed-kph", "0", "--ideal")
    eig = np.linalg.eigvals(plant.dyn.system_matrix())
    osc = eig[eig.imag > 0]
    osc = osc[np.argsort(np.abs(osc))]
    natural_hz = np.abs(osc) / (2 * np.pi)
    damped_hz = osc.imag / (2 * np.pi)
    # Table 1: two body modes between 1 and 2 Hz, two wheel-hop modes of about 10-12 Hz
    assert np.all((natural_hz[:2] > 1.0) & (natural_hz[:2] < 2.0)), natural_hz
    assert np.all((natural_hz[2:] > 10.0) & (natural_hz[2:] < 12.5)), natural_hz
    # GIVEN: a free response from a displaced body and wheels
    plant.dyn.state = np.array([0.02, 0.01, 0.01, -0.01, 0, 0, 0, 0])
    out = run_all(plant, 20.0)
    fs = plant.rate_hz

    def peak_hz(x, lo, hi):
        f, p = signal.periodogram(x - x.mean(), fs, nfft=2**18)
        band = (f > lo) & (f < hi)
        return f[band][np.argmax(p[band])]
    # THEN: each response's spectral peak sits at one of the eigenvalues' damped frequencies
    body_peak = peak_hz(out["heave_m"], 0.5, 5.0)
    assert min(abs(body_peak - damped_hz[:2])) < 0.05, (body_peak, damped_hz)
    # the wheel response (first 1 s) peaks near a wheel-hop frequency
    wheel_acc = out["corner_wheel_mps2"][: int(fs), 0]
    wheel_peak = peak_hz(wheel_acc, 5.0, 30.0)
    assert min(abs(wheel_peak - damped_hz[2:])) < 0.5, (wheel_peak, damped_hz)


def test_at_walking_pace_the_body_rises_nearly_the_full_bump_height():
    cfg, sc, plant = make_plant("--road", "bump", "--speed-kph", "2", "--ideal", "--bump-at-m", "3")
    out = run_all(plant, 7.0)
    l_f = cfg.vehicle["cg_to_front_axle_m"]
    front_body = out["heave_m"] - l_f * out["pitch_rad"]  # nose-down positive pitch lowers the front
    # nearly the full 50 mm (the 0.63 s bump excites the 1-1.3 Hz body modes: some overshoot)
    assert 0.045 < front_body.max() < 0.075
    # and the CG rises by the quasi-static share l_r / wheelbase of it, give or take the dynamics
    assert out["heave_m"].max() > 0.9 * 0.05 * (2.703 - 1.021) / 2.703


def test_raw_laser_1_at_30_kph_shows_the_papers_parts_a_b_c():
    cfg, sc, plant = make_plant("--road", "bump", "--speed-kph", "30", "--ideal", "--bump-at-m", "10")
    out = run_all(plant, 3.5)
    t = out["t_s"]
    v = 30 / 3.6
    raw = 0.45 - out["lasers"][0]["distance_m"]  # raw height: mount height minus distance
    t_laser = (10.0 + 0.175 - 1.0) / v           # laser 1 over the bump's crest
    t_wheel = (10.0 + 0.175) / v                 # front wheel on the crest
    # A: the laser sees the bump while the body is still: ~ +50 mm
    a = raw[np.abs(t - t_laser) < 0.02].max()
    assert 0.045 < a < 0.0505
    # B: once the wheel hits the bump the body moves up over flat road: raw height goes negative
    b = raw[(t > t_wheel) & (t < t_wheel + 0.3)].min()
    assert b < -0.003
    # C: afterwards the body oscillates over flat road (at a body mode) and decays
    after = raw[t > t_wheel + 0.3]
    assert np.ptp(after) > 0.002
    assert np.abs(after[-40:]).max() < np.abs(after[:80]).max()


def test_a_grade_moves_the_load_to_the_rear_tyres_by_the_textbook_load_transfer():
    # GIVEN: a 2 m hill over 100 m at walking pace (quasi-static), with and without a grade's load
    # transfer (--grade-load-transfer; the textbook half-car has none).
    args = ("--road", "hill", "--hill-at-m", "5", "--hill-height-m", "2", "--hill-length-m", "100",
            "--speed-kph", "10", "--ideal")
    cfg, _, plain = make_plant(*args)
    _, _, loaded = make_plant(*args, "--grade-load-transfer")
    a, b = run_all(plain, 25.0), run_all(loaded, 25.0)
    v = cfg.vehicle
    wb, lf = v["wheelbase_m"], v["cg_to_front_axle_m"]
    # WHEN: the car is where the grade is steepest (a quarter of the hill: pi * 2 / 100 = 6.3 %)
    i = np.argmin(np.abs(a["front_axle_distance_m"] - lf - (5 + 25)))  # the CG there
    grade = np.pi * 2 / 100
    # THEN: without it the body lies on the road's line (nose up by the grade: pitch is nose-down
    # positive) ...
    assert a["pitch_rad"][i] == pytest.approx(-np.arctan(grade), rel=0.01)
    # ... and with it the car squats further: M g h sin(grade) / wheelbase off the front tyres onto
    # the rear, through springs and tyres in series, pitches it against the road by G sin(grade),
    # G = M g h (1 / k_f + 1 / k_r) / wheelbase^2.
    def series(k):
        return k * v["tyre_stiffness_npm"] / (k + v["tyre_stiffness_npm"])
    compliance = (1 / series(v["front_suspension_stiffness_npm"]) + 1 / series(v["rear_suspension_stiffness_npm"])) / wb**2
    expected = -v["body_mass_kg"] * 9.80665 * v["cg_height_m"] * compliance * np.sin(np.arctan(grade))
    assert b["pitch_rad"][i] - a["pitch_rad"][i] == pytest.approx(expected, rel=0.01)
    assert 2e-3 < -expected < 6e-3  # a few milliradians, as a real car squats on a 6 % grade
    # A level road has none.
    j = np.argmin(np.abs(a["front_axle_distance_m"] - 2.0))
    assert b["pitch_rad"][j] == pytest.approx(a["pitch_rad"][j], abs=1e-9)


def test_tyre_lifts_off_over_the_bump_and_lands_again_instead_of_pulling_the_road():
    import roadprofile._plant as pl
    cfg, sc, plant = make_plant("--road", "bump", "--speed-kph", "30", "--ideal", "--bump-at-m", "5")
    t = np.arange(0.0, 1.5, plant.substep_s)
    u = plant._inputs(t)
    k_t, c_t = cfg.vehicle["tyre_stiffness_npm"], cfg.vehicle["tyre_damping_nspm"]

    def run(lift_off):
        sim = pl.HalfCarSimulator(cfg.vehicle, plant.substep_s, lift_off)
        o = sim.run(u, 1)  # every sub-step
        x = o["state"]
        total = sim.front_static_load_n + k_t * (u[:, 0] - x[:, 2]) + c_t * (u[:, 1] - x[:, 6])
        return o["front_in_contact"], total, x
    contact, total, x = run(True)
    # GIVEN lift-off: the front wheel leaves the road over the bump's far side and lands again
    assert (~contact).sum() > 20
    assert contact[-1000:].all()
    air = ~contact
    # while airborne the tyre is unloaded (spring at or past its free length) or would pull
    w = plant.dyn.front_static_load_n
    spring = w + k_t * (u[air, 0] - x[air, 2])
    assert np.all(np.minimum(spring, spring + c_t * (u[air, 1] - x[air, 6])) <= 1e-6)
    # in contact the tyre only ever pushes
    assert total[contact].min() > -1.0
    # WITHOUT lift-off the linear tyre pulls the wheel down (tension), which a real tyre cannot
    contact_lin, total_lin, x_lin = run(False)
    assert contact_lin.all()
    assert total_lin.min() < -500.0
    assert np.max(np.abs(x_lin[:, 2] - x[:, 2])) > 1e-3


@pytest.mark.parametrize("speed", ["30", "60"])
def test_halving_the_step_changes_the_sensor_outputs_by_less_than_a_micrometre(speed):
    args = ("--road", "bump", "--speed-kph", speed, "--ideal", "--bump-at-m", "3")
    _, _, p1 = make_plant(*args, substep_s=1e-4)
    _, _, p2 = make_plant(*args, substep_s=5e-5)
    a, b = run_all(p1, 1.5), run_all(p2, 1.5)
    for i in range(2):
        assert np.max(np.abs(a["lasers"][i]["distance_m"] - b["lasers"][i]["distance_m"])) < 1e-6
    assert np.max(np.abs(a["heave_m"] - b["heave_m"])) < 1e-6


def test_iso_8608_class_c_road_has_the_class_psd():
    from roadprofile.sim.roads import IsoRandomRoad
    road = IsoRandomRoad("C", 2000.0, seed=3, start_m=0.0)
    x = np.arange(10.0, 2000.0, 0.01)
    n, g = signal.welch(road.height_m(x), fs=100.0, nperseg=2**14)
    band = (n > 0.05) & (n < 5.0)
    expected = 256e-6 * (n[band] / 0.1) ** -2.0
    ratio = g[band] / expected
    assert 0.8 < np.median(ratio) < 1.2, np.median(ratio)
    # and each octave stays within +-50 % (Welch estimates scatter)
    for lo in (0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2):
        sel = (n[band] >= lo) & (n[band] < 2 * lo)
        assert 0.5 < np.mean(ratio[sel]) < 1.5, (lo, np.mean(ratio[sel]))


def test_accelerometer_and_gyro_noise_have_the_configured_density():
    cfg, _, plant = make_plant("--road", "flat", "--speed-kph", "0", "--seed", "5")
    out = run_all(plant, 60.0)
    fs = plant.rate_hz
    f, p = signal.welch(out["imu_accel_mps2"][:, 2], fs, nperseg=2048)
    band = (f > 5) & (f < 90)
    density = np.sqrt(np.median(p[band]))
    want = np.hypot(cfg.simulation.accel_noise_density_mps2_per_rthz,
                    cfg.simulation.accel_quantisation_mps2 / np.sqrt(12 * fs / 2))
    assert abs(density / want - 1) < 0.1, (density, want)
    f, p = signal.welch(out["imu_gyro_radps"][:, 1], fs, nperseg=2048)
    density = np.sqrt(np.median(p[(f > 5) & (f < 90)]))
    want = np.hypot(cfg.simulation.gyro_noise_density_radps_per_rthz,
                    cfg.simulation.gyro_quantisation_radps / np.sqrt(12 * fs / 2))
    assert abs(density / want - 1) < 0.1, (density, want)
    # GPS speed noise std
    sp = out["speed_meas_mps"][out["speed_valid"]]
    assert sp.size > 250
    assert abs(np.std(sp) / cfg.simulation.speed_noise_std_mps - 1) < 0.2 or np.mean(sp) < 0.1


def test_ideal_flag_turns_every_imperfection_off():
    _, _, plant = make_plant("--road", "flat", "--speed-kph", "0", "--ideal")
    out = run_all(plant, 1.0)
    assert np.ptp(out["imu_accel_mps2"][:, 2]) == 0.0
    assert out["lasers"][0]["valid"].all() and out["speed_valid"].all()


def test_same_seed_gives_identical_logs_and_another_seed_does_not(tmp_path):
    def log(name, seed):
        p = tmp_path / name
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(p),
                        "--duration-s", "2", "--seed", str(seed)], check=True)
        return p.read_bytes()
    a, b, c = log("a", 7), log("b", 7), log("c", 8)
    assert a == b
    assert a != c


def test_the_log_holds_late_speed_after_later_sensor_messages(sim_log):
    import lcm
    from roadprofile.lcm_util import decode_any
    path = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    newest = 0
    late = 0
    for e in lcm.EventLog(str(path), "r"):
        m = decode_any(e.data)
        if e.channel == "VEHICLE_SPEED":
            assert e.timestamp - m.utime == 100000
            late += m.utime < newest
        newest = max(newest, m.utime)
    assert late > 10


def test_the_live_sim_paces_its_first_events_even_when_the_plant_is_slow_to_build(bus_url):
    # Building the plant and its first chunk takes a while; the events of that while must still
    # go out at their own pace, not in one burst a receiver's socket buffer may not hold.
    import threading
    import time
    import lcm
    from roadprofile.sim.events import BusPublisher
    received = []
    lc = lcm.LCM(bus_url)
    lc.subscribe("PACE", lambda ch, data: received.append(time.monotonic()))
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            lc.handle_timeout(50)
    t = threading.Thread(target=spin)
    t.start()
    try:
        start = 1_000_000
        pub = BusPublisher(bus_url, 1.0, start)
        time.sleep(0.4)  # the plant being built
        for k in range(60):  # 0.3 s of a 200 Hz sensor
            pub((start + 5000 * k, 0, "PACE", b"x" * 64))
        time.sleep(0.2)
    finally:
        stop.set()
        t.join()
    assert len(received) >= 50
    assert received[-1] - received[0] == pytest.approx(0.295 * (len(received) - 1) / 59, abs=0.05)


def test_vectorised_packers_match_lcm_gen_encoders_byte_for_byte():
    import roadprofile as rp
    from roadprofile.sim import lcm_pack
    r = random.Random(9)
    ut = np.array([r.randrange(2**60) for _ in range(5)])
    vals = np.array([r.uniform(-1, 1) for _ in range(5)])
    got = lcm_pack.pack_laser(ut, "LASER_2", vals, vals > 0)
    for i in range(5):
        m = rp.laser_height_t(); m.utime = int(ut[i]); m.sensor_id = "LASER_2"; m.distance_m = float(vals[i]); m.valid = bool(vals[i] > 0)
        assert got[i] == m.encode()
    acc, gyr = np.random.default_rng(1).normal(size=(5, 3)), np.random.default_rng(2).normal(size=(5, 3))
    for i, b in enumerate(lcm_pack.pack_imu(ut, acc, gyr)):
        m = rp.imu_t(); m.utime = int(ut[i]); m.accel_mps2 = list(acc[i]); m.gyro_radps = list(gyr[i])
        assert b == m.encode()
    body, wheel = np.random.default_rng(3).normal(size=(5, 4)), np.random.default_rng(4).normal(size=(5, 4))
    for i, b in enumerate(lcm_pack.pack_corner(ut, body, wheel)):
        m = rp.corner_accel_t(); m.utime = int(ut[i]); m.body_mps2 = list(body[i]); m.wheel_mps2 = list(wheel[i])
        assert b == m.encode()
    for i, b in enumerate(lcm_pack.pack_speed(ut, vals, vals > 0)):
        m = rp.vehicle_speed_t(); m.utime = int(ut[i]); m.speed_mps = float(vals[i]); m.valid = bool(vals[i] > 0)
        assert b == m.encode()
    lasers = [("LASER_1", vals, vals * 2), ("LASER_2", vals * 3, vals * 4)]
    for i, b in enumerate(lcm_pack.pack_truth(ut, vals, vals, vals, vals, lasers)):
        m = rp.sim_truth_t(); m.utime = int(ut[i])
        m.front_axle_distance_m = m.speed_mps = m.body_heave_m = m.body_pitch_rad = float(vals[i])
        m.num_lasers = 2
        m.lasers = []
        for sid, foot, road in lasers:
            t = rp.laser_truth_t(); t.sensor_id = sid; t.footprint_distance_m = float(foot[i]); t.road_height_m = float(road[i])
            m.lasers.append(t)
        assert b == m.encode()


def test_csv_road_combined_features_and_csv_speed_profile(tmp_path):
    from plant_helpers import plant_args
    from roadprofile.sim.roads import Bump, IsoRandomRoad
    from roadprofile.sim.scenario import make_road, make_speed
    # A road CSV reproduces its points; features add up.
    x = np.linspace(0, 50, 501)
    z = 0.01 * np.sin(x)
    csv = tmp_path / "road.csv"
    np.savetxt(csv, np.c_[x, z], delimiter=",", header="distance_m,height_m", comments="")
    road = make_road(f"csv:{csv}", plant_args())
    np.testing.assert_allclose(road.height_m(x), z, atol=1e-12)
    both = make_road(f"bump+iso-C", plant_args("--bump-at-m", "20", "--seed", "3"))
    q = np.linspace(0, 60, 2001)
    ref = Bump(20.0).height_m(q) + IsoRandomRoad("C", 500.0, seed=1003, start_m=10.0).height_m(q)
    np.testing.assert_allclose(both.height_m(q), ref, atol=1e-12)
    # A hill is the bump's raised cosine, long: its crest at the middle, its steepest grade
    # pi * height / length at a quarter.
    hill = make_road("hill", plant_args("--hill-at-m", "50", "--hill-height-m", "2", "--hill-length-m", "100"))
    assert hill.height_m(100.0) == pytest.approx(2.0)
    assert hill.slope(75.0) == pytest.approx(np.pi * 2.0 / 100.0, rel=1e-9)
    assert hill.slope(125.0) == pytest.approx(-np.pi * 2.0 / 100.0, rel=1e-9)
    assert hill.height_m(49.0) == 0.0 and hill.height_m(151.0) == 0.0
    with pytest.raises(ValueError, match="unknown feature"):
        make_road("cobbles", plant_args())
    # A speed CSV: piecewise-linear speed, distance its exact integral.
    sp = tmp_path / "speed.csv"
    sp.write_text("time_s,speed_mps\n0,10\n2,10\n4,0\n")
    prof = make_speed(plant_args("--speed-csv", str(sp)))
    assert prof.distance_m(2.0) == pytest.approx(20.0)
    assert prof.distance_m(4.0) == pytest.approx(30.0)
    assert prof.distance_m(9.0) == pytest.approx(30.0)
    # A stop and go: 3 m/s^2 from 10 m/s to a stop at 2 + 10/3 s, standing 5 s, 2 m/s^2 back.
    sg = make_speed(plant_args("--speed-kph", "36", "--brake-mps2", "3", "--brake-at-s", "2", "--stand-s", "5",
                               "--accel-mps2", "2"))
    t_stop = 2.0 + 10.0 / 3.0
    assert sg.speed_mps(t_stop + 2.5) == 0.0 and sg.distance_m(t_stop + 4.0) == pytest.approx(20.0 + 100.0 / 6.0)
    assert sg.speed_mps(t_stop + 5.0 + 2.5) == pytest.approx(5.0) and sg.speed_mps(60.0) == pytest.approx(10.0)
    with pytest.raises(ValueError, match="--stand-s needs"):
        make_speed(plant_args("--stand-s", "5", "--brake-mps2", "3"))
