"""roadprofile-estimator end to end: replay of simulated logs scored against truth (a short version
of the accuracy benchmark, same thresholds on the median), determinism, the Python module giving
the same numbers, live on LCM giving the same numbers as replay, and bad input."""

import os
import re
import subprocess
import sys
import time

import lcm
import numpy as np
import pytest

from conftest import LiveProcesses
from plant_helpers import imu_pitched_plant_config
from roadprofile.lcm_util import decode_any, lcm_env
from roadprofile.scoring import score_log

BUMP = (30.0, 30.35)


def replay(bin_dir, log, out, *extra):
    return subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "--output", str(out),
                           *extra], capture_output=True, text=True, env=lcm_env())


def channel_bytes(path, channel):
    return [e.data for e in lcm.EventLog(str(path), "r") if e.channel == channel]


@pytest.mark.parametrize("speed,after_target,bump_target", [("10", 2.0, 1.5), ("30", 0.8, 0.5), ("60", 0.5, 0.5)])
def test_bump_accuracy_meets_the_targets_and_halves_the_papers_error(bin_dir, sim_log, tmp_path, speed, after_target, bump_target):
    after, bump, paper_after = [], [], []
    for seed in (11, 12, 13):
        log = sim_log(f"bump{speed}_{seed}", "--road", "bump", "--speed-kph", speed, "--seed", str(seed))
        for mode in ("complementary", "paper"):
            out = tmp_path / f"{mode}{seed}.lcmlog"
            assert replay(bin_dir, log, out, "--mode", mode).returncode == 0
            s = score_log(str(out), bump=BUMP)["lasers"]
            worst_after = max(v.after_bump_rms_mm for v in s.values())
            if mode == "paper":
                paper_after.append(worst_after)
            else:
                after.append(worst_after)
                bump.append(max(v.bump_height_error_mm for v in s.values()))
    assert np.median(after) <= after_target, after
    assert np.median(bump) <= bump_target, bump
    assert max(after) <= 2 * after_target
    # the default mode's error is at most half of mode paper's where the paper's is above 0.5 mm
    assert np.median(paper_after) > 0.5 and np.median(after) <= 0.5 * np.median(paper_after)


def test_another_car_is_estimated_as_well_when_its_config_describes_it(bin_dir, root, sim_log, tmp_path):
    """config/compact_suv.yaml: other masses, springs, geometry and laser mounts. The plant drives
    that car; the estimator with its config meets the paper car's targets at 30 km/h, and with the
    paper car's config (the wrong lasers' mounts) it does not."""
    suv = root / "config" / "compact_suv.yaml"
    right, wrong = [], []
    for seed in (11, 12):
        log = sim_log(f"suv_bump30_{seed}", "--config", str(suv), "--road", "bump", "--speed-kph", "30",
                      "--seed", str(seed))
        for cfg, into in ((suv, right), (root / "config" / "paper_halfcar.yaml", wrong)):
            out = tmp_path / f"{cfg.stem}{seed}.lcmlog"
            assert replay(bin_dir, log, out, "--config", str(cfg)).returncode == 0
            s = score_log(str(out), bump=BUMP)["lasers"]
            into.append((max(v.after_bump_rms_mm for v in s.values()), max(v.bump_height_error_mm for v in s.values())))
    assert np.median([a for a, _ in right]) <= 0.8 and np.median([b for _, b in right]) <= 0.5, right
    assert min(a for a, _ in wrong) > 2 * max(a for a, _ in right), (right, wrong)


def test_a_drive_that_starts_braking_is_compensated_as_well_as_one_that_brakes_later(bin_dir, sim_log, tmp_path):
    """The braking starts with the drive (40 -> 10 km/h at 3 m/s^2 from 0.01 s, before the first
    GPS sample arrives): the braking model must see it from the first accelerometer sample, or the
    braking gain learns the late onset as a weak braking and every pitch is 5 mrad short (1.4 mm
    RMS, 2.9 mm bump height error). The braking target (0.5 mm) on the median, and the 10 km/h
    bump height target (the car reaches the bump at 10 km/h)."""
    rms, bump = [], []
    for seed in (11, 12, 13):
        log = sim_log(f"brake_start_{seed}", "--road", "bump", "--speed-kph", "40", "--brake-mps2", "3",
                      "--brake-at-s", "0.01", "--to-kph", "10", "--seed", str(seed))
        out = tmp_path / f"b{seed}.lcmlog"
        assert replay(bin_dir, log, out).returncode == 0
        s = score_log(str(out), bump=BUMP)["lasers"]
        rms.append(max(v.rms_mm for v in s.values()))
        bump.append(max(v.bump_height_error_mm for v in s.values()))
    assert np.median(rms) <= 0.5 and max(rms) <= 1.0, rms
    assert np.median(bump) <= 1.5 and max(bump) <= 3.0, bump


def test_corner_messages_after_the_lasers_of_their_instant_change_nothing(bin_dir, sim_log, tmp_path):
    """The plant sends IMU, CORNER_ACCEL, LASER_1, LASER_2 at each instant; another simulator or
    car may send the corners last. The heights must be the same (the inertial step the lasers
    needed is taken again once its corners come, to micrometres), and the corners count as used:
    before, they were dropped (status: no corner accelerometers, heights 30 % worse)."""
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    late = tmp_path / "corners_late.lcmlog"
    out_w = lcm.EventLog(str(late), "w", overwrite=True)
    group = []
    def flush():
        for e in sorted(group, key=lambda e: e.channel == "CORNER_ACCEL"):  # stable: corners last
            out_w.write_event(e.timestamp, e.channel, e.data)
        group.clear()
    for e in lcm.EventLog(str(log), "r"):
        if group and e.timestamp != group[0].timestamp:
            flush()
        group.append(e)
    flush()
    out_w.close()
    heights, flags = {}, {}
    for name, src in (("plant order", log), ("corners last", late)):
        out = tmp_path / f"{name}.lcmlog"
        assert replay(bin_dir, src, out).returncode == 0
        heights[name] = np.array([decode_any(d).height_m for d in channel_bytes(out, "ROAD_PROFILE")])
        flags[name] = [decode_any(d).fault_flags for d in channel_bytes(out, "ESTIMATOR_STATUS")][-1]
    np.testing.assert_allclose(heights["corners last"], heights["plant order"], rtol=0, atol=2e-6)
    assert not flags["corners last"] & (1 << 3), "no corner accelerometers (faults::kNoCornerAccel)"


def test_offline_mode_is_as_accurate_and_holds_the_position_better_at_10_kph(bin_dir, sim_log, tmp_path):
    """--offline smooths the speed over the whole log: at 10 km/h the road position over any 10 m
    is within the 8 cm target on every seed (the causal filter's start-up is near it). Its heights
    are the default mode's, but for the order: --offline takes the messages in the order they were
    measured, so the GPS, which comes 0.1 s late, no longer marks the samples before it invalid."""
    drift, drift_causal = [], []
    for seed in (11, 12, 13):
        log = sim_log(f"bump10_{seed}", "--road", "bump", "--speed-kph", "10", "--seed", str(seed))
        out = {}
        for name, extra in (("default", ()), ("offline", ("--offline",))):
            o = tmp_path / f"{name}{seed}.lcmlog"
            r = replay(bin_dir, log, o, *extra)
            assert r.returncode == 0, r.stderr
            out[name] = score_log(str(o), bump=BUMP)["lasers"]
        for sid in out["default"]:
            d, f = out["default"][sid], out["offline"][sid]
            assert f.valid_fraction >= d.valid_fraction
            # The same heave and pitch; the speed's samples come in at other points of the stream.
            assert f.rms_mm <= 1.05 * d.rms_mm and f.after_bump_rms_mm <= 1.05 * d.after_bump_rms_mm
            assert abs(f.bump_height_error_mm - d.bump_height_error_mm) < 0.1
        drift.append(max(v.position_drift_10m_cm for v in out["offline"].values()))
        drift_causal.append(max(v.position_drift_10m_cm for v in out["default"].values()))
    assert max(drift) < 8.0, drift
    assert np.median(drift) < 0.75 * np.median(drift_causal), (drift, drift_causal)


def test_offline_needs_a_log(bin_dir):
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--offline"], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 2 and "--offline needs --replay" in r.stderr


def test_iso_class_c_road_accuracy_and_preview(bin_dir, sim_log, tmp_path):
    log = sim_log("isoC", "--road", "iso-C", "--speed-kph", "50", "--road-length-m", "200", "--seed", "21")
    out = tmp_path / "c.lcmlog"
    assert replay(bin_dir, log, out).returncode == 0
    s = score_log(str(out))
    assert max(v.rms_mm for v in s["lasers"].values()) <= 0.6
    assert s["preview_rms_mm"] <= 1.0
    # the uncompensated signal is an order of magnitude worse: the test can fail
    assert min(v.raw_rms_mm for v in s["lasers"].values()) > 5.0


def test_ideal_sensors_on_the_iso_class_c_road_leave_a_tenth_of_a_millimetre(bin_dir, sim_log, tmp_path):
    # GIVEN: ideal sensors on 200 m of class C road at 50 km/h, the bench's row and its ten seeds
    # (the median is the target; three seeds are too few: seeds 1 and 2 are 0.12 and 0.16 mm). The
    # first two seconds decide it: with the heave's start-up warm-up at one time constant of 0.5 s
    # (commit a0d3aaf) the median was 0.13 mm and the worst seed 0.32.
    rms = []
    for seed in range(1, 11):
        log = sim_log(f"isoC_ideal{seed}", "--road", "iso-C", "--speed-kph", "50", "--road-length-m", "200", "--ideal",
                      "--seed", str(seed))
        out = tmp_path / f"ideal{seed}.lcmlog"
        assert replay(bin_dir, log, out).returncode == 0
        rms.append(max(v.rms_mm for v in score_log(str(out))["lasers"].values()))
    # THEN: the target on the median, and no seed worse than twice it
    assert np.median(rms) <= 0.1, rms
    assert max(rms) <= 0.2, rms


def test_the_status_reports_the_x_accelerometer_offset_the_speed_filter_learnt(bin_dir, root, tmp_path):
    # GIVEN: the same drive (same seed: the same sensor biases) with the plant's IMU level, and
    # pitched 1 deg nose down on its mount, the estimator's config unchanged
    learnt = []
    for deg in (0.0, 1.0):
        plant = imu_pitched_plant_config(root, tmp_path, deg)
        log, out = tmp_path / f"mis{deg}.lcmlog", tmp_path / f"mis{deg}.out.lcmlog"
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(plant), "--output",
                        str(log), "--road", "bump", "--speed-kph", "30", "--duration-s", "20", "--seed", "3"], check=True)
        assert replay(bin_dir, log, out).returncode == 0
        status = [decode_any(e.data) for e in lcm.EventLog(str(out), "r")
                  if e.channel == "ESTIMATOR_STATUS"]
        assert len(status) >= 15
        learnt.append((status[-1].accel_x_offset_mps2, status[-1].gyro_bias_radps))
    # THEN: ESTIMATOR_STATUS carries the offset, and the two differ by -g sin(1 deg) = -0.171 m/s^2
    # (what roadprofile-calibrate would write into estimator.accel_x_offset_mps2); the gyro bias is
    # the same sensor's in both
    assert learnt[1][0] - learnt[0][0] == pytest.approx(-9.80665 * np.sin(np.radians(1.0)), abs=0.02)
    assert learnt[1][1] == pytest.approx(learnt[0][1], abs=2e-4)
    assert learnt[0][1] != 0.0


def test_the_status_is_ok_during_the_warm_up_and_counts_nothing_twice(bin_dir, sim_log, tmp_path):
    # A clean drive: the outputs are valid from the start, so the start-up warm-up is state OK
    # with its bit (128), never DEGRADED; no channel counts a drop, a rejection or a gap.
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    out = tmp_path / "o.lcmlog"
    assert replay(bin_dir, log, out).returncode == 0
    status = [decode_any(e.data) for e in lcm.EventLog(str(out), "r") if e.channel == "ESTIMATOR_STATUS"]
    warm = [s for s in status if s.fault_flags & 128]
    assert warm, "no status during the warm-up"
    assert all(s.state == 1 for s in warm if s.fault_flags == 128), [(s.state, s.fault_flags) for s in warm]
    last = {c.channel: c for c in status[-1].channels}
    for c in last.values():
        assert (c.dropped_count, c.rejected_count, c.gap_count) == (0, 0, 0), c.channel


def test_check_config_prints_every_value_with_its_unit(bin_dir, root, tmp_path):
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--check-config", str(root / "config" / "paper_halfcar.yaml")],
                       capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 0, r.stderr
    numeric = [line for line in r.stdout.splitlines() if re.match(r"^\s+[a-z_]+: -?[\d.e+-]+\b", line)]
    assert len(numeric) > 40
    assert all("# " in line for line in numeric), [line for line in numeric if "# " not in line]
    assert re.search(r"body_mass_kg: 765\s+# kg", r.stdout) and re.search(r"rate_hz: 200\s+# Hz", r.stdout)
    bad = tmp_path / "bad.yaml"
    bad.write_text("vehicel: {}\n")
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--check-config", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "bad.yaml" in r.stderr


def test_replay_is_deterministic_and_copies_the_inputs_through(bin_dir, sim_log, tmp_path):
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    a, b = tmp_path / "a.lcmlog", tmp_path / "b.lcmlog"
    assert replay(bin_dir, log, a).returncode == 0
    assert replay(bin_dir, log, b).returncode == 0
    assert a.read_bytes() == b.read_bytes()
    for ch in ("LASER_1", "LASER_2", "IMU", "CORNER_ACCEL", "VEHICLE_SPEED", "SIM_TRUTH"):
        assert channel_bytes(a, ch) == channel_bytes(log, ch)
    prof = [decode_any(d) for d in channel_bytes(a, "ROAD_PROFILE")]
    assert len(prof) == 2 * len(channel_bytes(log, "LASER_1"))
    assert all(np.isfinite([p.height_m, p.distance_m, p.body_heave_m, p.body_pitch_rad]).all() for p in prof)
    status = [decode_any(d) for d in channel_bytes(a, "ESTIMATOR_STATUS")]
    assert status, "status at 1 Hz"
    rates = {c.channel: c.rate_hz for c in status[-1].channels}
    assert abs(rates["IMU"] - 200) < 5 and abs(rates["VEHICLE_SPEED"] - 5) < 1.5
    previews = [decode_any(d) for d in channel_bytes(a, "ROAD_PREVIEW")]
    t = [p.utime for p in previews]
    assert 45 <= len(t) / ((t[-1] - t[0]) / 1e6) <= 55


def test_python_module_gives_the_same_numbers_as_the_replay(bin_dir, sim_log, tmp_path):
    from roadprofile.core import run_log
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    out = tmp_path / "r.lcmlog"
    assert replay(bin_dir, log, out).returncode == 0
    prof = [decode_any(d) for d in channel_bytes(out, "ROAD_PROFILE")]
    mod = run_log(str(log))
    for sid in ("LASER_1", "LASER_2"):
        ref = [p for p in prof if p.sensor_id == sid]
        m = mod[sid]
        assert len(ref) == len(m["utime"])
        np.testing.assert_array_equal([p.utime for p in ref], m["utime"])
        np.testing.assert_array_equal([p.height_m for p in ref], m["height_m"])
        np.testing.assert_array_equal([p.distance_m for p in ref], m["distance_m"])
        np.testing.assert_array_equal([p.valid for p in ref], m["valid"])


def live_drive_and_its_replay(bin_dir, tmp_path, bus_url):
    """A drive on the bus with the estimator live and lcm-logger recording, then the recorded
    inputs replayed: (the estimator's exit code, the live points both runs saw the same inputs
    for, the replay's points by (sensor, utime))."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    rec = tmp_path / "live.lcmlog"
    with LiveProcesses() as live:
        live.logger(bus_url, rec)
        est = live.estimator(bus_url)
        time.sleep(0.5)
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--lcm-url", bus_url, "--road", "bump",
                        "--bump-at-m", "8", "--speed-kph", "30", "--duration-s", "2.5"], check=True)
        time.sleep(0.5)
    events = list(lcm.EventLog(str(rec), "r"))
    live_points = [decode_any(e.data) for e in events if e.channel == "ROAD_PROFILE"]
    # Replay the inputs exactly as they were received.
    inputs = tmp_path / "inputs.lcmlog"
    w = lcm.EventLog(str(inputs), "w", overwrite=True)
    for e in events:
        if e.channel not in ("ROAD_PROFILE", "ROAD_PREVIEW", "ESTIMATOR_STATUS"):
            w.write_event(e.timestamp, e.channel, e.data)
    w.close()
    out = tmp_path / "replayed.lcmlog"
    assert replay(bin_dir, inputs, out).returncode == 0
    again = {(p.sensor_id, p.utime): (p.height_m, p.distance_m, p.valid)
             for p in (decode_any(d) for d in channel_bytes(out, "ROAD_PROFILE"))}
    # UDP can lose a packet on a busy machine, and the logger and the estimator lose different
    # ones. Up to the first input the logger missed (a 200 Hz sensor sample or a 5 Hz GPS
    # sample: a GPS sample moves every point after its instant), both saw the same inputs: there
    # every point must be identical.
    periods_us = {"IMU": 5000, "CORNER_ACCEL": 5000, "LASER_1": 5000, "LASER_2": 5000, "VEHICLE_SPEED": 200000}
    utimes = {}
    for e in events:
        if e.channel in periods_us:
            utimes.setdefault(e.channel, []).append(decode_any(e.data).utime)
    first_missing = min((u[i - 1] + periods_us[ch] for ch, u in utimes.items() for i in range(1, len(u))
                         if u[i] - u[i - 1] > 1.5 * periods_us[ch]), default=None)
    compared = [p for p in live_points if first_missing is None or p.utime < first_missing]
    return est.returncode, compared, again


def test_live_on_lcm_gives_the_same_numbers_as_replay(bin_dir, tmp_path, bus_url):
    bus_url += "&recv_buf_size=4194304"  # fewer drops on a busy machine
    # A drive where lcm-logger lost an input early leaves too little to compare: such a drive
    # says nothing about the estimator, so it is driven again (at most three drives).
    for attempt in range(3):
        returncode, compared, again = live_drive_and_its_replay(bin_dir, tmp_path / f"drive{attempt}", bus_url)
        assert returncode == 0  # clean exit on SIGINT
        if len(compared) >= 0.9 * 2 * 500:
            break
    assert len(compared) >= 0.9 * 2 * 500, f"only {len(compared)} points before the first lost input"
    for p in compared:
        assert again[(p.sensor_id, p.utime)] == (p.height_m, p.distance_m, p.valid)


def thread_cores(pid, timeout_s=5.0):
    """The cores each thread of a process may run on, once LCM's receive thread is up."""
    def parse(text):
        cores = set()
        for part in text.split(","):
            a, _, b = part.partition("-")
            cores.update(range(int(a), int(b or a) + 1))
        return frozenset(cores)
    end = time.time() + timeout_s
    while True:
        tasks = os.listdir(f"/proc/{pid}/task")
        if len(tasks) >= 2 or time.time() > end:
            break
        time.sleep(0.05)
    allowed = []
    for t in tasks:
        with open(f"/proc/{pid}/task/{t}/status") as f:
            allowed += [parse(line.split(":", 1)[1].strip()) for line in f if line.startswith("Cpus_allowed_list:")]
    return allowed


@pytest.mark.parametrize("cpu", [None, "0", "any"])
def test_live_threads_share_one_core_unless_told_otherwise(bin_dir, bus_url, cpu):
    # LCM's receive thread hands every message to the main thread: on one core by default (the
    # start core) or with --cpu N, on every core the process may use with --cpu any.
    with LiveProcesses() as live:
        est = live.start([bin_dir / "roadprofile-estimator", "--quiet", "--lcm-url", bus_url,
                          *([] if cpu is None else ["--cpu", cpu])])
        time.sleep(0.3)
        allowed = thread_cores(est.pid)
    assert est.returncode == 0
    assert len(allowed) >= 2, "LCM's receive thread did not start"
    if cpu == "any":
        assert all(a == frozenset(os.sched_getaffinity(0)) for a in allowed)
    else:
        assert len(set(allowed)) == 1 and len(allowed[0]) == 1
        if cpu is not None:
            assert allowed[0] == {int(cpu)}


def test_garbage_and_wrong_types_on_input_channels_are_counted_not_fatal(bin_dir, sim_log, tmp_path):
    import roadprofile as rp
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    bad = tmp_path / "bad.lcmlog"
    w = lcm.EventLog(str(bad), "w", overwrite=True)
    rng = np.random.default_rng(0)
    wrong = rp.vehicle_speed_t()
    wrong.utime, wrong.speed_mps, wrong.valid = 1, 3.0, True
    for i, e in enumerate(lcm.EventLog(str(log), "r")):
        w.write_event(e.timestamp, e.channel, e.data)
        if i % 50 == 0:
            w.write_event(e.timestamp, "IMU", rng.bytes(int(rng.integers(0, 80))))
            w.write_event(e.timestamp, "LASER_1", wrong.encode())
            w.write_event(e.timestamp, "IMU", e.data[: len(e.data) // 2])
    w.close()
    out = tmp_path / "out.lcmlog"
    assert replay(bin_dir, bad, out).returncode == 0
    status = [decode_any(d) for d in channel_bytes(out, "ESTIMATOR_STATUS")]
    counts = {c.channel: c for c in status[-1].channels}
    assert counts["IMU"].rejected_count > 20 and counts["LASER_1"].rejected_count > 10
    good = tmp_path / "good.lcmlog"
    replay(bin_dir, log, good)
    a = [decode_any(d) for d in channel_bytes(out, "ROAD_PROFILE")]
    b = [decode_any(d) for d in channel_bytes(good, "ROAD_PROFILE")]
    assert [(p.height_m, p.valid) for p in a] == [(p.height_m, p.valid) for p in b]


def test_truncated_log_is_processed_up_to_the_damage(bin_dir, sim_log, tmp_path):
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    cut = tmp_path / "cut.lcmlog"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3 + 7])
    out = tmp_path / "out.lcmlog"
    r = replay(bin_dir, cut, out)
    assert r.returncode == 0
    assert "truncated at byte" in r.stderr
    assert len(channel_bytes(out, "ROAD_PROFILE")) > 1000


def test_refuses_to_overwrite_its_input_and_names_bad_config_keys(bin_dir, sim_log, tmp_path, root):
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    r = replay(bin_dir, log, log)
    assert r.returncode == 2 and "must not be the input" in r.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text((root / "config" / "paper_halfcar.yaml").read_text().replace("preview_rate_hz", "preview_rate"))
    r = replay(bin_dir, log, tmp_path / "o.lcmlog", "--config", str(bad))
    assert r.returncode == 2
    assert "bad.yaml: config key 'estimator.preview_rate' is not a known key" in r.stderr
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--replay", str(tmp_path / "nope.lcmlog"), "--output",
                        str(tmp_path / "o.lcmlog")], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 2 and "cannot open" in r.stderr


def test_refuses_a_log_on_a_pipe_rather_than_losing_half_of_it(bin_dir, tmp_path):
    # LCM's log reader seeks back after each event: on a pipe it silently drops every other one.
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--replay", str(fifo), "--output", str(tmp_path / "o.lcmlog")],
                       capture_output=True, text=True, env=lcm_env(), timeout=30)
    assert r.returncode == 2 and "not a regular file" in r.stderr
