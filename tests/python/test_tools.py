"""The test-day tools against a live plant on the bus (headless) and against logs: the text spy
reports the right rates, the live view redraws at 10 Hz or more, plot writes its figures and its
summary matches an independent computation, and bad files give clear errors."""

import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import LiveProcesses

from roadprofile.lcm_util import lcm_env


@pytest.fixture
def live_bus(bus_url, bin_dir):
    """Plant (real time, 6 s) and estimator running on a private bus."""
    with LiveProcesses() as live:
        live.estimator(bus_url)
        live.start([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--lcm-url", bus_url, "--road", "bump",
                    "--bump-at-m", "20", "--speed-kph", "30", "--duration-s", "6"], lcm=False)
        time.sleep(0.5)
        yield bus_url


def test_text_spy_reports_the_channel_rates(live_bus):
    out = subprocess.run([sys.executable, "-m", "roadprofile.cli", "spy", "--text", "--lcm-url", live_bus,
                          "--duration-s", "3"], capture_output=True, text=True, timeout=30).stdout
    rates = {m.group(1): float(m.group(2)) for m in re.finditer(r"^(\S+)\s+([\d.]+)", out, re.M)}
    for ch in ("IMU", "LASER_1", "LASER_2", "CORNER_ACCEL", "SIM_TRUTH"):
        assert abs(rates[ch] - 200) < 20, (ch, out)
    assert abs(rates["VEHICLE_SPEED"] - 5) < 1.5, out
    assert abs(rates["ROAD_PROFILE"] - 400) < 40, out
    assert abs(rates["ROAD_PREVIEW"] - 50) < 8, out
    assert "LASER_1 d=0.4" in out  # key fields of the last message
    # For a terminal over ssh: 80 columns, each channel's age, the status's faults by name.
    assert max(len(line) for line in out.splitlines()) <= 80, out
    ages = {m.group(1): float(m.group(2)) for m in re.finditer(r"^(\S+)\s+[\d.]+ *!?\s+\d+\s+([\d.]+)  ", out, re.M)}
    assert ages["IMU"] < 0.5 and ages["VEHICLE_SPEED"] < 0.5, out
    status = next(line for line in out.splitlines() if line.startswith("ESTIMATOR_STATUS"))
    assert re.search(r"\b(OK|STOPPED|STARTING|DEGRADED) (no faults|[a-z ,]+) \(complementary\)", status), status


def test_text_spy_warns_when_a_channel_is_slow_or_silent(bus_url):
    import lcm
    import roadprofile as rp
    spy = subprocess.Popen([sys.executable, "-m", "roadprofile.cli", "spy", "--text", "--lcm-url", bus_url,
                            "--duration-s", "2.5"], stdout=subprocess.PIPE, text=True)
    time.sleep(0.5)
    lc = lcm.LCM(bus_url)
    m = rp.imu_t()
    for i in range(40):  # 20 Hz instead of 200 Hz
        m.utime = i
        lc.publish("IMU", m.encode())
        time.sleep(0.05)
    out = spy.communicate(timeout=20)[0]
    assert "WARNING: IMU at" in out and "expected 200 Hz" in out
    assert "WARNING: LASER_1 silent" in out


def test_live_view_redraws_at_10_hz_or_more_headless(live_bus, tmp_path):
    png = tmp_path / "live.png"
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", "--live", "--lcm-url", live_bus,
                        "--duration-s", "3", "-o", str(png)], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, DISPLAY=""))
    hz = float(re.search(r"\(([\d.]+) Hz\)", r.stderr).group(1))
    assert hz >= 10.0, r.stderr
    assert png.stat().st_size > 10000


def test_live_view_takes_every_message_at_2000_per_second_while_it_redraws(bus_url, tmp_path):
    # The paper's rates make about 1,850 messages per second; publish 2,000 for 3 s (a profile
    # point in every fifth, the rest IMU samples) and count what the view received.
    import lcm
    import roadprofile as rp
    view = subprocess.Popen([sys.executable, "-m", "roadprofile.cli", "plot", "--live", "--lcm-url", bus_url,
                             "--duration-s", "6", "-o", str(tmp_path / "live.png")], stderr=subprocess.PIPE,
                            text=True, env=dict(os.environ, DISPLAY=""))
    # Subscribed once it says so: from there nothing may be lost. LCM may warn first (a receive
    # buffer capped by net.core.rmem_max).
    seen = [view.stderr.readline()]
    while "listening on" not in seen[-1] and seen[-1] and len(seen) < 20:
        seen.append(view.stderr.readline())
    assert "listening on" in seen[-1], seen
    lc = lcm.LCM(bus_url)
    imu, prof = rp.imu_t(), rp.road_profile_t()
    prof.sensor_id = "LASER_1"
    prof.valid = True
    sent, t0 = 0, time.monotonic()
    while sent < 6000:
        # 20 messages every 10 ms
        for _ in range(20):
            if sent % 5 == 0:
                prof.utime = int(1e6 * sent / 2000)
                prof.height_m = 0.001 * np.sin(sent / 100)
                lc.publish("ROAD_PROFILE", prof.encode())
            else:
                imu.utime = int(1e6 * sent / 2000)
                lc.publish("IMU", imu.encode())
            sent += 1
        time.sleep(max(0.0, t0 + sent / 2000 - time.monotonic()))
    rate = sent / (time.monotonic() - t0)
    err = view.communicate(timeout=30)[1]
    got = int(re.search(r"(\d+) messages", err).group(1))
    hz = float(re.search(r"\(([\d.]+) Hz\)", err).group(1))
    assert rate > 1900
    assert got >= 0.98 * sent, err
    assert hz >= 10.0, err
    assert "kept up" in err or "fell behind" in err


def test_plot_writes_figures_and_its_summary_matches_an_independent_computation(bin_dir, sim_log, tmp_path):
    import lcm
    from roadprofile.lcm_util import decode_any
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    out = tmp_path / "est.lcmlog"
    subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "--output", str(out)],
                   check=True, env=lcm_env())
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", str(out), "-o", str(tmp_path / "fig"),
                        "--bump-at-m", "30"], capture_output=True, text=True, check=True)
    for name in ("profile_vs_time", "profile_vs_distance", "body_motion", "preview", "status", "iri", "psd"):
        assert (tmp_path / "fig" / f"{name}.png").stat().st_size > 20000
    # Independent bump height from the raw messages: max over the bump minus the level before it.
    truth, prof = {}, []
    for e in lcm.EventLog(str(out), "r"):
        if e.channel == "SIM_TRUTH":
            m = decode_any(e.data)
            truth[m.utime] = m
        elif e.channel == "ROAD_PROFILE":
            prof.append(decode_any(e.data))
    pts = [(truth[p.utime].lasers[0].footprint_distance_m, p.height_m, truth[p.utime].lasers[0].road_height_m)
           for p in prof if p.sensor_id == "LASER_1" and p.valid]
    x, h, z = np.array(pts).T
    on, base = (x >= 30) & (x <= 30.35), (x > 29) & (x < 30)
    err = abs((h[on].max() - np.median(h[base])) - (z[on].max() - np.median(z[base]))) * 1e3
    line = next(l for l in r.stdout.splitlines() if l.startswith("LASER_1"))
    assert float(line.split()[6]) == pytest.approx(err, abs=0.006)


def test_plot_gives_clear_errors_for_bad_files(tmp_path, sim_log):
    junk = tmp_path / "junk.lcmlog"
    junk.write_bytes(b"this is not a log" * 10)
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", str(junk)], capture_output=True, text=True)
    assert r.returncode == 2 and "not an LCM log" in r.stderr
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", str(tmp_path / "none.lcmlog")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "no such file" in r.stderr
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    cut = tmp_path / "cut.lcmlog"
    data = log.read_bytes()
    cut.write_bytes(data[: len(data) // 2 + 5])
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "plot", str(cut), "-o", str(tmp_path / "f")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "truncated or damaged at byte" in r.stderr
    assert (tmp_path / "f" / "profile_vs_time.png").exists() is False  # no ROAD_PROFILE in a raw sim log
    assert "replay it through" in r.stderr


def test_the_live_estimator_logs_a_health_line(bus_url, bin_dir):
    # What `journalctl -u` shows of a running estimator: state, faults by name, each input's rate.
    import signal
    est = subprocess.Popen([str(bin_dir / "roadprofile-estimator"), "--lcm-url", bus_url, "--health-s", "1"],
                           stderr=subprocess.PIPE, text=True, env=lcm_env(), start_new_session=True)
    try:
        time.sleep(0.5)
        sim = subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--lcm-url", bus_url, "--road",
                              "bump", "--speed-kph", "30", "--duration-s", "4"], timeout=60)
        assert sim.returncode == 0
        time.sleep(1.2)
    finally:
        os.killpg(est.pid, signal.SIGINT)
        err = est.communicate(timeout=10)[1]
    health = [line for line in err.splitlines() if "; inputs " in line]
    assert len(health) >= 3, err
    moving = [line for line in health if re.search(r"IMU (19\d|20\d) Hz", line)]
    assert moving, health
    assert re.match(r"roadprofile-estimator: (OK|STARTING|DEGRADED|STOPPED), faults: [a-z ,]+; inputs ", moving[-1])
    assert "LASER_1" in moving[-1] and "points" in moving[-1]


def test_spy_text_on_a_log_stops_at_its_end_with_every_message_counted(sim_log):
    # `spy --text --log FILE` plays the log onto a private bus and ends by itself once the log has
    # played: usable in a script. Its table counts what the log holds.
    import lcm
    log = sim_log("bump30_11", "--road", "bump", "--speed-kph", "30", "--seed", "11")
    in_log = sum(1 for e in lcm.EventLog(str(log), "r") if e.channel == "LASER_1")
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "spy", "--text", "--log", str(log), "--speed", "4"],
                       capture_output=True, text=True, timeout=120, env=lcm_env())
    assert r.returncode == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("LASER_1 "))
    counted = int(row.split()[2])
    assert counted >= 0.98 * in_log, (counted, in_log)
    assert time.monotonic() - t0 < 60


def test_the_readmes_demo_runs_and_leaves_nothing_new_in_the_checkout(root, tmp_path):
    # The README's first command, as a user runs it (tools/demo: bootstrap, then the live demo),
    # into a folder of the test's; afterwards the checkout has no file that is neither tracked
    # nor ignored (a build log in the root, a stray output).
    before = set(subprocess.run(["git", "-C", str(root), "ls-files", "--others", "--exclude-standard"],
                                capture_output=True, text=True, check=True).stdout.split())
    r = subprocess.run([str(root / "tools" / "demo"), "-o", str(tmp_path / "demo")], capture_output=True, text=True,
                       timeout=600, env=lcm_env())
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert (tmp_path / "demo" / "accuracy.txt").stat().st_size > 0
    assert list((tmp_path / "demo" / "plots").glob("*.png"))
    after = set(subprocess.run(["git", "-C", str(root), "ls-files", "--others", "--exclude-standard"],
                               capture_output=True, text=True, check=True).stdout.split())
    assert after <= before, f"new untracked files: {sorted(after - before)}"
