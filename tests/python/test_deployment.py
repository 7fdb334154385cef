"""In-car deployment: the install tree, the Debian package, systemd's notify protocol and watchdog on
a real socket, real-time scheduling refused with a reason."""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import roadprofile
from conftest import BUILD
from roadprofile.lcm_util import lcm_env

# What a bare shell on the car has: no venv, no LD_LIBRARY_PATH, no checkout.
BARE_ENV = {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "LANG": "C.UTF-8"}


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)


def test_install_runs_from_its_prefix_alone_and_uninstalls(sim_log, tmp_path):
    prefix = tmp_path / "prefix"
    r = run(["cmake", "--install", BUILD, "--prefix", prefix])
    assert r.returncode == 0, r.stderr
    try:
        est = prefix / "bin" / "roadprofile-estimator"
        for rel in ["bin/roadprofile-calibrate", "bin/roadprofile-recorder", "bin/roadprofile",
                    "share/roadprofile/config/paper_halfcar.yaml",
                    "include/roadprofile/road_profile_t.hpp", "share/java/roadprofile_lcmtypes.jar",
                    "lib/systemd/system/roadprofile-estimator.service", "lib/systemd/system/roadprofile-recorder.service",
                    "lib/roadprofile/site/bin/lcm-logger", "lib/roadprofile/site/bin/lcm-logplayer",
                    "lib/roadprofile/site/lib/liblcm.so.1"]:
            assert (prefix / rel).exists(), rel
        # One version everywhere: the package's.
        for cmd in ([est], [prefix / "bin" / "roadprofile-calibrate"], [prefix / "bin" / "roadprofile-recorder"],
                    [sys.executable, prefix / "bin" / "roadprofile"]):
            r = run([*cmd, "--version"], env=BARE_ENV, cwd=tmp_path)
            assert r.returncode == 0 and r.stdout.split()[-1] == roadprofile.__version__, r.stdout + r.stderr
        # The installed estimator's default config is the installed one, not this checkout's: a
        # channel renamed there shows in the replay's output.
        cfg = prefix / "share/roadprofile/config/paper_halfcar.yaml"
        text = cfg.read_text()
        assert "profile_channel: ROAD_PROFILE" in text
        cfg.write_text(text.replace("profile_channel: ROAD_PROFILE", "profile_channel: ROAD_PROFILE_INSTALLED"))
        log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
        out = tmp_path / "out.lcmlog"
        r = run([est, "--quiet", "--replay", log, "-o", out], env=BARE_ENV, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        import lcm
        channels = {e.channel for e in lcm.EventLog(str(out), "r")}
        assert "ROAD_PROFILE_INSTALLED" in channels and "ROAD_PROFILE" not in channels
        r = run([est, "--check-config", cfg], env=BARE_ENV)
        assert r.returncode == 0 and "profile_channel: ROAD_PROFILE_INSTALLED" in r.stdout
        # The Python CLI with its own LCM module, bindings and plant from the prefix (the
        # checkout's package is not on its path: it runs from <prefix>/lib/roadprofile/site).
        sim = tmp_path / "sim.lcmlog"
        r = run([sys.executable, prefix / "bin" / "roadprofile", "sim", "--quiet", "-o", sim, "--duration-s", "2"],
                env=BARE_ENV, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert {"IMU", "LASER_1", "LASER_2", "VEHICLE_SPEED"} <= {e.channel for e in lcm.EventLog(str(sim), "r")}
        # The units are valid for systemd and name the installed programs.
        units = sorted((prefix / "lib/systemd/system").glob("*.service"))
        if shutil.which("systemd-analyze"):
            r = run(["systemd-analyze", "verify", *units])
            assert r.returncode == 0, r.stderr
        est_unit = (prefix / "lib/systemd/system/roadprofile-estimator.service").read_text()
        assert f"ExecStart={est} " in est_unit and "Type=notify" in est_unit and "WatchdogSec=" in est_unit
        rec_unit = (prefix / "lib/systemd/system/roadprofile-recorder.service").read_text()
        assert f"ExecStart={prefix}/bin/roadprofile-recorder " in rec_unit and "--split-mb=" in rec_unit and "ExecReload=" in rec_unit
    finally:
        r = run(["cmake", "--build", BUILD, "--target", "uninstall"])
    assert r.returncode == 0, r.stderr
    left = [p for p in prefix.rglob("*") if p.is_file()] if prefix.exists() else []
    assert not left, f"left after uninstall: {left[:5]}"


@pytest.mark.skipif(not shutil.which("cpack") or not shutil.which("dpkg-deb"), reason="needs cpack and dpkg-deb")
def test_the_debian_package_holds_the_programs_configs_types_and_units(tmp_path):
    r = run(["cpack", "-G", "DEB", "-B", tmp_path], cwd=BUILD)
    assert r.returncode == 0, r.stdout + r.stderr
    debs = list(tmp_path.glob("*.deb"))
    arch = run(["dpkg", "--print-architecture"]).stdout.strip()
    assert [d.name for d in debs] == [f"roadprofile_{roadprofile.__version__}_{arch}.deb"]
    files = set(re.findall(r"\s\./(\S+)", run(["dpkg-deb", "-c", debs[0]]).stdout))
    for rel in ["usr/bin/roadprofile-estimator", "usr/bin/roadprofile-calibrate", "usr/bin/roadprofile",
                "usr/share/roadprofile/config/paper_halfcar.yaml", "usr/share/roadprofile/config/compact_suv.yaml",
                "usr/include/roadprofile/road_profile_t.hpp",
                "usr/share/java/roadprofile_lcmtypes.jar", "usr/lib/systemd/system/roadprofile-estimator.service",
                "usr/lib/systemd/system/roadprofile-recorder.service", "usr/lib/roadprofile/site/roadprofile/cli.py",
                "usr/lib/roadprofile/site/lcm/__init__.py", "usr/share/doc/roadprofile/LCM-COPYING",
                "usr/lib/sysctl.d/60-roadprofile-lcm.conf"]:
        assert rel in files, rel
    assert not [f for f in files if "__pycache__" in f or f.startswith("usr/local")]
    info = run(["dpkg-deb", "-I", debs[0]]).stdout
    depends = re.search(r"Depends: (.*)", info).group(1)
    for dep in ["libsystemd0", "libyaml-cpp", "python3-numpy", "libglib2.0-0"]:
        assert dep in depends, depends
    # Unpacked, the programs find their libraries and the unit names /usr.
    root = tmp_path / "root"
    root.mkdir()
    subprocess.run(f"dpkg-deb --fsys-tarfile {debs[0]} | tar -x -C {root}", shell=True, check=True)
    r = run([root / "usr/bin/roadprofile-estimator", "--version"], env=BARE_ENV)
    assert r.returncode == 0, r.stderr
    assert "ExecStart=/usr/bin/roadprofile-estimator " in (root / "usr/lib/systemd/system/roadprofile-estimator.service").read_text()
    # The kernel gives LCM's sockets buffers for a burst of messages: 2 MB by default (LCM's guide),
    # and lets a program ask for more than the live view's 2 MB.
    sysctl = dict(re.findall(r"^(net\.core\.\w+)\s*=\s*(\d+)", (root / "usr/lib/sysctl.d/60-roadprofile-lcm.conf").read_text(), re.M))
    assert int(sysctl["net.core.rmem_default"]) >= 2 * 1024 * 1024, sysctl
    assert int(sysctl["net.core.rmem_max"]) > 2 * 1024 * 1024, sysctl


@pytest.mark.skipif(not shutil.which("cpack") or not shutil.which("dpkg"), reason="needs cpack and dpkg")
def test_the_debian_package_installs_and_removes_cleanly_with_dpkg(tmp_path):
    # A real dpkg -i and -r, into a scratch root of its own (--root, with its own database), the
    # maintainer scripts run as on a car (without chroot; they go by $DPKG_ROOT). The machine's
    # own dpkg database and /usr are not touched; the package's dependencies are not installed
    # there, so they are forced.
    r = run(["cpack", "-G", "DEB", "-B", tmp_path / "deb"], cwd=BUILD)
    assert r.returncode == 0, r.stdout + r.stderr
    deb = next((tmp_path / "deb").glob("*.deb"))
    root = tmp_path / "root"
    for d in ("var/lib/dpkg/info", "var/lib/dpkg/updates", "var/lib/dpkg/triggers", "run/systemd/system"):
        (root / d).mkdir(parents=True)
    for f in ("status", "available"):
        (root / "var/lib/dpkg" / f).write_text("")
    dpkg = ["dpkg", f"--root={root}", "--force-depends", "--force-script-chrootless", "--force-not-root"]
    # A systemctl that records what the scripts ask of it, first on PATH.
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "systemctl").write_text(f"#!/bin/sh\necho \"$@\" >> {tmp_path}/systemctl.log\n")
    (fake / "systemctl").chmod(0o755)
    env = dict(os.environ, PATH=f"{fake}:{os.environ['PATH']}")
    r = subprocess.run([*dpkg, "-i", str(deb)], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    listed = run(["dpkg-query", f"--admindir={root}/var/lib/dpkg", "-W", "-f=${Status}", "roadprofile"]).stdout
    assert listed == "install ok installed", listed
    assert (root / "usr/bin/roadprofile-estimator").is_file()
    r = run([root / "usr/bin/roadprofile-estimator", "--version"], env=BARE_ENV)
    assert r.returncode == 0 and roadprofile.__version__ in r.stdout, r.stdout + r.stderr
    assert "daemon-reload" in (tmp_path / "systemctl.log").read_text()
    assert "restart systemd-sysctl.service" in (tmp_path / "systemctl.log").read_text()
    r = subprocess.run([*dpkg, "-r", "roadprofile"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    calls = (tmp_path / "systemctl.log").read_text()
    assert "stop roadprofile-estimator.service roadprofile-recorder.service" in calls
    assert "disable roadprofile-estimator.service roadprofile-recorder.service" in calls
    left = [p.relative_to(root) for p in (root / "usr").rglob("*") if p.is_file()]
    assert left == [], left
    r = subprocess.run([*dpkg, "--purge", "roadprofile"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    listed = run(["dpkg-query", f"--admindir={root}/var/lib/dpkg", "-W", "-f=${Status}", "roadprofile"])
    assert "roadprofile" not in listed.stdout or "not-installed" in listed.stdout, listed.stdout


class NotifySocket:
    """systemd's side of the notify protocol: a datagram socket that collects what the service sends."""

    def __init__(self, path):
        self.path = str(path)
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(self.path)
        self.sock.settimeout(0.05)
        self.messages = []  # (monotonic time, {key: value})

    def collect(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                data = self.sock.recv(4096).decode()
            except socket.timeout:
                continue
            self.messages.append((time.monotonic(), dict(line.split("=", 1) for line in data.splitlines() if "=" in line)))

    def times(self, key, since=0.0):
        return [t for t, m in self.messages if key in m and t >= since]

    def close(self):
        self.sock.close()


def test_the_estimator_tells_systemd_it_is_ready_and_pings_its_watchdog_from_the_main_loop(tmp_path, bus_url):
    notify = NotifySocket(tmp_path / "notify")
    watchdog_s = 0.4
    env = {**lcm_env(), "NOTIFY_SOCKET": notify.path, "WATCHDOG_USEC": str(int(watchdog_s * 1e6))}
    est = subprocess.Popen([str(BUILD / "bin" / "roadprofile-estimator"), "--lcm-url", bus_url, "--health-s", "0.5"],
                           env=env, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        notify.collect(1.0)
        ready = [m for _, m in notify.messages if m.get("READY") == "1"]
        assert ready and "subscribed" in ready[0].get("STATUS", ""), notify.messages
        # Idle (no sensor on the bus), the loop still runs: pings at half the watchdog period.
        pings = notify.times("WATCHDOG")
        assert len(pings) >= 1.0 / watchdog_s, pings
        assert max(b - a for a, b in zip(pings, pings[1:])) < watchdog_s
        # While a drive comes in, pings go on and the health line reaches systemd's STATUS.
        sim = subprocess.Popen([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--lcm-url", bus_url,
                                "--road", "bump", "--speed-kph", "30", "--duration-s", "2"])
        t0 = time.monotonic()
        notify.collect(2.0)
        sim.wait(20)
        pings = notify.times("WATCHDOG", since=t0)
        assert len(pings) >= 1.5 / watchdog_s and max(b - a for a, b in zip(pings, pings[1:])) < watchdog_s
        statuses = [m["STATUS"] for t, m in notify.messages if t >= t0 and "STATUS" in m]
        assert any("LASER_1" in s for s in statuses), statuses
        # A main loop that does not run gets no ping: stopped (SIGSTOP), none come; resumed, they do.
        os.kill(est.pid, signal.SIGSTOP)
        notify.collect(0.3)  # what was already sent
        t_stop = time.monotonic()
        notify.collect(3 * watchdog_s)
        assert notify.times("WATCHDOG", since=t_stop) == []
        os.kill(est.pid, signal.SIGCONT)
        t_cont = time.monotonic()
        notify.collect(2 * watchdog_s)
        assert notify.times("WATCHDOG", since=t_cont)
        est.send_signal(signal.SIGTERM)
        assert est.wait(10) == 0
        notify.collect(0.2)
        assert any(m.get("STOPPING") == "1" for _, m in notify.messages)
    finally:
        if est.poll() is None:
            est.kill()
        notify.close()


def test_realtime_priority_refused_says_which_capability_is_missing():
    cmd = [str(BUILD / "bin" / "roadprofile-estimator"), "--realtime-priority", "50", "--health-s", "0"]
    if os.geteuid() == 0:
        if not shutil.which("setpriv"):
            pytest.skip("root without setpriv: cannot drop the capability")
        # As an unprivileged user: no CAP_SYS_NICE, RLIMIT_RTPRIO 0.
        cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "--inh-caps=-all", *cmd]
    p = subprocess.Popen(cmd, env=lcm_env(), stderr=subprocess.PIPE, text=True)
    try:
        err = p.communicate(timeout=5)[1]
    except subprocess.TimeoutExpired:
        p.terminate()
        p.wait()
        pytest.skip("this account may use SCHED_FIFO: nothing refused to check")
    assert p.returncode == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "CAP_SYS_NICE" in lines[0] and "RLIMIT_RTPRIO" in lines[0], err
