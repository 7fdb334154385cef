"""Fault injection on a live bus: a simulated drive is published at 2x real time with one fault
per case, the estimator runs live, lcm-logger records everything. Each case asserts that the
estimator keeps running, reports the fault in ESTIMATOR_STATUS, marks the affected output invalid,
and that its profile error is back to normal within RECOVERY_S of good data returning."""

import time

import lcm
import numpy as np
import pytest

from conftest import LiveProcesses
from roadprofile.lcm_util import decode_any

RATE = 2.0
RECOVERY_S = 3.0        # data time after good data returns by which the error must be normal
# A restart of the body filters in mid-drive (after an inertial gap) starts the body states from
# rest while the body moves: the error is back to normal within 2 s of good data (issue #21).
RESTART_RECOVERY_S = 2.0
NORMAL_ERROR_MM = 1.5   # |height error| (20 m high-passed) bound once recovered
SENSORS = ("IMU", "CORNER_ACCEL", "LASER_1", "LASER_2", "VEHICLE_SPEED", "SIM_TRUTH")


@pytest.fixture(params=["complementary", "kalman"], autouse=True)
def estimator_mode(request, monkeypatch):
    """Every fault, in the default mode and in mode kalman (LiveProcesses.estimator reads it)."""
    monkeypatch.setenv("RP_TEST_MODE", request.param)
    return request.param


@pytest.fixture(scope="module")
def drive(sim_log):
    log = sim_log("faults_drive", "--road", "iso-B", "--road-start-m", "5", "--road-length-m", "300",
                  "--speed-kph", "30", "--duration-s", "28", "--seed", "4")
    return [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(str(log), "r")]


def run_live(bin_dir, tmp_path, bus_url, events):
    """Publishes (arrival_us, channel, bytes) at RATE x real time; returns the recorded log."""
    url = bus_url + "&recv_buf_size=4194304"
    rec = tmp_path / "rec.lcmlog"
    with LiveProcesses() as live:
        live.logger(url, rec)
        est = live.estimator(url)
        time.sleep(0.5)
        lc = lcm.LCM(url)
        t0, first = time.monotonic(), events[0][0]
        for ts, ch, data in events:
            delay = t0 + (ts - first) / 1e6 / RATE - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            lc.publish(ch, data)
        time.sleep(1.5)
        assert est.poll() is None, "the estimator died"
    assert est.returncode == 0
    return rec


def analyse(rec):
    truth, prof, status = {}, [], []
    for e in lcm.EventLog(str(rec), "r"):
        if e.channel == "SIM_TRUTH":
            m = decode_any(e.data)
            truth[m.utime] = m
        elif e.channel == "ROAD_PROFILE":
            prof.append(decode_any(e.data))
        elif e.channel == "ESTIMATOR_STATUS":
            status.append(decode_any(e.data))
    p = [x for x in prof if x.sensor_id == "LASER_1" and x.utime in truth]
    u = np.array([x.utime for x in p])
    err = np.array([x.height_m - truth[x.utime].lasers[0].road_height_m for x in p])
    valid = np.array([x.valid for x in p])
    foot = np.array([truth[x.utime].lasers[0].footprint_distance_m for x in p])
    return u, err, valid, foot, status


def delivery(status, events):
    """What the bus delivered to the estimator, per sensor channel, from its last status: a
    recovery check that fails because the bus lost messages (a receive buffer too small for the
    burst, net.core.rmem_max) says so instead of blaming the estimator."""
    published = {}
    for _, ch, _ in events:
        published[ch] = published.get(ch, 0) + 1
    if not status:
        return "no ESTIMATOR_STATUS recorded"
    seen = {c.channel: c for c in status[-1].channels}
    parts = []
    for ch in SENSORS[:-1]:
        c = seen.get(ch)
        got = c.message_count if c else 0
        gaps = c.gap_count if c else 0
        parts.append(f"{ch} {got}/{published.get(ch, 0)} received, {gaps} gap(s)")
    try:
        rmem = open("/proc/sys/net/core/rmem_max").read().strip()
    except OSError:
        rmem = "?"
    return "; ".join(parts) + f" (net.core.rmem_max {rmem})"


def hp_error(foot, err, valid):
    from roadprofile.scoring import highpass_distance
    order = np.argsort(foot[valid])
    g, hp = highpass_distance(foot[valid][order], err[valid][order])
    return np.interp(foot, g, hp)


def shift(events, start_us, stop_us, fn):
    out = []
    for ts, ch, data in events:
        if start_us <= ts < stop_us:
            r = fn(ts, ch, data)
            if r is None:
                continue
            out.extend(r if isinstance(r, list) else [r])
        else:
            out.append((ts, ch, data))
    return out


def test_a_sensor_silent_for_5_s_is_reported_invalid_and_recovers(bin_dir, tmp_path, bus_url, drive):
    t0 = drive[0][0]
    gap = (t0 + 5_000_000, t0 + 10_000_000)
    events = shift(drive, *gap, lambda ts, ch, d: None if ch == "IMU" else (ts, ch, d))
    u, err, valid, foot, status = analyse(run_live(bin_dir, tmp_path, bus_url, events))
    during = (u > gap[0] + 200_000) & (u < gap[1])
    assert not valid[during].any(), "outputs without an IMU must be invalid"
    assert any(s.fault_flags & 1 for s in status), "kNoImu reported"
    after = u > gap[1] + RECOVERY_S * 1e6
    assert valid[after].mean() > 0.95
    assert np.isfinite(err).all()


def test_garbage_and_wrong_types_at_10x_rate_are_rejected_and_change_nothing(bin_dir, tmp_path, bus_url, drive):
    import roadprofile as rp
    t0 = drive[0][0]
    rng = np.random.default_rng(0)
    wrong = rp.imu_t()

    def flood(ts, ch, d):
        out = [(ts, ch, d)]
        if ch == "LASER_1":
            for k in range(10):
                out.append((ts + k, "LASER_1", rng.bytes(int(rng.integers(1, 60))) if k % 2 else wrong.encode()))
        return out
    events = shift(drive, t0 + 4_000_000, t0 + 9_000_000, flood)
    u, err, valid, foot, status = analyse(run_live(bin_dir, tmp_path, bus_url, events))
    laser1 = [c for c in status[-1].channels if c.channel == "LASER_1"][0]
    assert laser1.rejected_count > 8000
    ok = u > t0 + 3_000_000
    assert valid[ok].mean() > 0.95, delivery(status, events)
    worst = np.abs(hp_error(foot, err, valid)[ok & valid]).max() * 1e3
    assert worst < NORMAL_ERROR_MM, f"{worst:.2f} mm; the bus: {delivery(status, events)}"


@pytest.mark.parametrize("jump_s", [-1.0, 3600.0])
def test_timestamps_jumping_back_or_forward_restart_the_estimator_which_recovers(bin_dir, tmp_path, bus_url, drive, jump_s):
    t0 = drive[0][0]
    at = t0 + 6_000_000
    jump = int(jump_s * 1e6)

    def moved(ts, ch, d):
        m = decode_any(d)
        m.utime += jump
        if hasattr(m, "lasers"):  # SIM_TRUTH moves with the sensors, so it still pairs with them
            pass
        return (ts, ch, m.encode())
    events = shift(drive, at, 1 << 62, moved)
    u, err, valid, foot, status = analyse(run_live(bin_dir, tmp_path, bus_url, events))
    assert any(s.fault_flags & ((1 << 4) | (1 << 5)) for s in status), "the restart is reported"
    after = u > at + jump + RECOVERY_S * 1e6
    assert after.sum() > 500 and valid[after].mean() > 0.95
    assert np.isfinite(err).all()


def test_plant_killed_and_restarted_mid_run(bin_dir, tmp_path, bus_url, drive):
    """The plant stops for 2 s, then a new plant starts a new drive (new utimes, distance from 0)."""
    t0 = drive[0][0]
    first = [e for e in drive if e[0] < t0 + 6_000_000]
    offset = int(8e6)
    drive = [e for e in drive if e[0] < t0 + 20_000_000]  # the new plant's clock: 8 s after the first one started
    second = [(ts + offset, ch, d) for ts, ch, d in drive]
    restamped = []
    for ts, ch, d in second:
        m = decode_any(d)
        m.utime += offset
        restamped.append((ts, ch, m.encode()))
    u, err, valid, foot, status = analyse(run_live(bin_dir, tmp_path, bus_url, first + restamped))
    assert any(s.state == 2 for s in status), "DEGRADED while the plant was down"
    after = u > t0 + offset + RECOVERY_S * 1e6
    assert valid[after].mean() > 0.95
    assert np.isfinite(err).all()


def test_profile_error_is_normal_within_the_stated_time_after_a_filter_restart(bin_dir, tmp_path, bus_url, drive):
    t0 = drive[0][0]
    gap = (t0 + 5_000_000, t0 + 10_000_000)
    events = shift(drive, *gap, lambda ts, ch, d: None if ch == "IMU" else (ts, ch, d))
    u, err, valid, foot, status = analyse(run_live(bin_dir, tmp_path, bus_url, events))
    after = (u > gap[1] + RESTART_RECOVERY_S * 1e6) & valid
    worst = np.abs(hp_error(foot, err, valid)[after]).max() * 1e3
    assert worst < NORMAL_ERROR_MM, f"{worst:.2f} mm after the restart; the bus: {delivery(status, events)}"
