"""The message contract: every type round-trips Python -> C++ -> Python over real LCM (udpm on
loopback, ttl=0) and through log files written by one language and read by the other; fingerprints
are golden; bad bytes give clear errors."""

import os
import random
import subprocess

import lcm
import pytest

import roadprofile as rp
from roadprofile.lcm_util import DecodeError, decode_any, lcm_env

# Golden fingerprints: a change to any message changes these. Update them only on purpose, with a
# note in the commit message, because every logger, plotter and controller out there depends on them.
GOLDEN_FINGERPRINTS = {
    "laser_height_t": "de06769533bf004a", "imu_t": "69e6d10eafec4043", "corner_accel_t": "ceaee014e6bacde7",
    "vehicle_speed_t": "c7f256e4a98e1502", "road_profile_t": "b4506ef924e3675a",
    "road_preview_t": "bce165c46976a7ad", "channel_status_t": "459d447962b6993b",
    "estimator_status_t": "378ce8d4aec7cfd5", "laser_truth_t": "7c46fadb8d3913a1",
    "sim_truth_t": "4acd48d4d082f538", "road_roughness_t": "c717d475ad9809b0",
}


def sample_messages(rng: random.Random):
    """One message of every top-level type with random contents."""
    f = lambda: rng.uniform(-10, 10)  # noqa: E731
    m = []
    x = rp.laser_height_t(); x.utime = rng.randrange(2**62); x.sensor_id = "LASER_2"; x.distance_m = f(); x.valid = True; m.append(x)
    x = rp.imu_t(); x.utime = rng.randrange(2**62); x.accel_mps2 = [f() for _ in range(3)]; x.gyro_radps = [f() for _ in range(3)]; m.append(x)
    x = rp.corner_accel_t(); x.utime = 5; x.body_mps2 = [f() for _ in range(4)]; x.wheel_mps2 = [f() for _ in range(4)]; m.append(x)
    x = rp.vehicle_speed_t(); x.utime = 7; x.speed_mps = f(); x.valid = False; m.append(x)
    x = rp.road_profile_t(); x.utime = 9; x.sensor_id = "LASER_1"; x.distance_m = f(); x.height_m = f()
    x.raw_height_m = f(); x.body_heave_m = f(); x.body_pitch_rad = f(); x.valid = True; m.append(x)
    x = rp.road_preview_t(); x.utime = 11; x.front_axle_distance_m = f(); x.speed_mps = f(); x.spacing_m = 0.01
    x.num_points = 37; x.height_m = [f() for _ in range(37)]; x.valid = [rng.random() < 0.5 for _ in range(37)]; m.append(x)
    x = rp.estimator_status_t(); x.utime = 13; x.state = 2; x.mode = "complementary"; x.fault_flags = 5
    x.accel_x_offset_mps2 = f(); x.gyro_bias_radps = f()
    chans = []
    for name in ("IMU", "LASER_1"):
        c = rp.channel_status_t(); c.channel = name; c.message_count = 200; c.rate_hz = 199.5
        c.dropped_count = 1; c.invalid_count = 2; c.rejected_count = 3; c.last_utime = 99; chans.append(c)
    x.num_channels = 2; x.channels = chans; m.append(x)
    x = rp.sim_truth_t(); x.utime = 15; x.front_axle_distance_m = f(); x.speed_mps = f(); x.body_heave_m = f()
    x.body_pitch_rad = f(); lt = []
    for sid in ("LASER_1", "LASER_2"):
        t = rp.laser_truth_t(); t.sensor_id = sid; t.footprint_distance_m = f(); t.road_height_m = f(); lt.append(t)
    x.num_lasers = 2; x.lasers = lt; m.append(x)
    x = rp.road_roughness_t(); x.utime = 17; x.sensor_id = "LASER_1"; x.start_m = 100.0; x.end_m = 200.0
    x.iri_m_per_km = f(); x.valid_fraction = rng.random(); x.valid = True; m.append(x)
    return m


def test_every_top_level_type_is_covered():
    covered = {type(m).__name__ for m in sample_messages(random.Random(0))}
    assert covered == set(rp.MESSAGE_TYPES) - {"channel_status_t", "laser_truth_t"}


def test_fingerprints_are_golden():
    got = {n: getattr(rp, n)._get_packed_fingerprint().hex() for n in rp.MESSAGE_TYPES}
    assert got == GOLDEN_FINGERPRINTS


def test_round_trip_python_cpp_python_on_udpm(bin_dir, bus_url):
    msgs = sample_messages(random.Random(1))
    proc = subprocess.Popen([str(bin_dir / "rp-lcm-echo"), "--bus", bus_url, "--count", str(len(msgs))],
                            stdout=subprocess.PIPE, env=lcm_env(), text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        lc = lcm.LCM(bus_url)
        got = {}
        for m in msgs:
            name = type(m).__name__
            lc.subscribe(f"{name}_FROM_CPP", lambda ch, data: got.__setitem__(ch, data))
        for m in msgs:
            lc.publish(f"{type(m).__name__}_TO_CPP", m.encode())
        for _ in range(200):
            if len(got) == len(msgs):
                break
            lc.handle_timeout(50)
        for m in msgs:
            data = got[f"{type(m).__name__}_FROM_CPP"]
            assert data == m.encode(), type(m).__name__
            assert type(decode_any(data)) is type(m)
    finally:
        proc.kill()
        proc.wait()


def test_round_trip_through_logs_python_to_cpp_to_python(bin_dir, tmp_path):
    msgs = sample_messages(random.Random(2))
    a, b = tmp_path / "py.lcmlog", tmp_path / "cpp.lcmlog"
    log = lcm.EventLog(str(a), "w", overwrite=True)
    for i, m in enumerate(msgs):
        log.write_event(1000 + i, f"{type(m).__name__}_TO_CPP", m.encode())
    log.close()
    out = subprocess.run([str(bin_dir / "rp-lcm-echo"), "--log-in", str(a), "--log-out", str(b)],
                         capture_output=True, text=True, env=lcm_env(), check=True)
    assert f"echoed {len(msgs)} events" in out.stdout
    events = list(lcm.EventLog(str(b), "r"))
    assert [e.channel for e in events] == [f"{type(m).__name__}_FROM_CPP" for m in msgs]
    assert [e.timestamp for e in events] == [1000 + i for i in range(len(msgs))]
    for e, m in zip(events, msgs):
        assert e.data == m.encode()


def test_truncated_and_corrupted_messages_are_rejected_in_python():
    m = sample_messages(random.Random(3))[5]  # road_preview_t, variable length
    data = m.encode()
    with pytest.raises(DecodeError, match="truncated or corrupt"):
        decode_any(data[:-5])
    with pytest.raises(DecodeError, match="unknown fingerprint"):
        decode_any(b"\x01" * 8 + data[8:])
    with pytest.raises(DecodeError, match="too short"):
        decode_any(b"\x00\x01")


def test_truncated_and_corrupted_messages_are_rejected_in_cpp(bin_dir, tmp_path):
    msgs = sample_messages(random.Random(4))
    a, b = tmp_path / "bad.lcmlog", tmp_path / "out.lcmlog"
    log = lcm.EventLog(str(a), "w", overwrite=True)
    good = msgs[0].encode()
    log.write_event(1, "TRUNC_TO_CPP", msgs[5].encode()[:-3])
    log.write_event(2, "JUNK_TO_CPP", os.urandom(40))
    log.write_event(3, "GOOD_TO_CPP", good)
    log.close()
    out = subprocess.run([str(bin_dir / "rp-lcm-echo"), "--log-in", str(a), "--log-out", str(b)],
                         capture_output=True, text=True, env=lcm_env())
    assert out.returncode == 0
    assert "cannot decode message on TRUNC_TO_CPP" in out.stderr
    assert "cannot decode message on JUNK_TO_CPP" in out.stderr
    events = list(lcm.EventLog(str(b), "r"))
    assert [e.data for e in events] == [good]


def test_config_errors_name_the_key_from_python(tmp_path, root):
    from roadprofile import _core
    text = (root / "config" / "paper_halfcar.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("wheelbase_m:", "wheelbse_m:"))
    with pytest.raises(_core.ConfigError, match=r"bad.yaml: config key 'vehicle.wheelbse_m' is not a known key"):
        _core.validate_config(str(bad))
    bad.write_text(text.replace("  substep_s: 0.0001", "  substep_ss: 0.0001"))
    from roadprofile.config import Config
    with pytest.raises(ValueError, match=r"simulation.substep_ss' is not a known key \(did you mean 'simulation.substep_s'"):
        Config(str(bad))


def test_java_types_jar_has_every_type(root):
    import zipfile
    from roadprofile.lcm_util import types_jar
    names = set(zipfile.ZipFile(types_jar()).namelist())
    for t in rp.MESSAGE_TYPES:
        assert f"roadprofile/{t}.class" in names
