"""roadprofile-recorder, the in-car recorder, on a real loopback bus: bursts recorded whole (where
lcm-logger keeps about 30 of one), a new file at each SIGHUP and every --split-mb, a clean close
on SIGINT, and the disk quota and bad options refused in one line before anything is written."""

import signal
import subprocess
import time

import lcm

from conftest import BUILD, LiveProcesses

RECORDER = BUILD / "bin" / "roadprofile-recorder"


def events(path):
    return [(e.channel, e.data) for e in lcm.EventLog(str(path), "r")]


def publish_bursts(url, bursts, size, channel="BURST"):
    """Bursts of `size` messages as fast as they go, numbered in their data; 0.3 s apart."""
    lc = lcm.LCM(url)
    sent = []
    for b in range(bursts):
        for i in range(size):
            data = f"{b}:{i}".encode().ljust(100, b".")
            lc.publish(channel, data)
            sent.append(data)
        time.sleep(0.3)
    return sent


def test_bursts_are_recorded_whole_and_in_order(tmp_path, bus_url):
    url = bus_url + "&recv_buf_size=4194304"
    with LiveProcesses() as live:
        rec = live.start([RECORDER, "--quiet", "--lcm-url", url, "-o", tmp_path / "drive.lcmlog"])
        time.sleep(0.5)
        sent = publish_bursts(url, 5, 300)
        time.sleep(0.5)
        assert rec.poll() is None
    assert rec.returncode == 0
    assert [d for c, d in events(tmp_path / "drive.lcmlog.00") if c == "BURST"] == sent


def test_a_reload_starts_a_new_file_and_a_stop_closes_it(tmp_path, bus_url):
    with LiveProcesses() as live:
        rec = live.start([RECORDER, "--quiet", "--lcm-url", bus_url, "-o", tmp_path / "drive-%Y.lcmlog"])
        time.sleep(0.5)
        first = publish_bursts(bus_url, 1, 20)
        rec.send_signal(signal.SIGHUP)
        time.sleep(0.5)
        second = publish_bursts(bus_url, 1, 20)
        time.sleep(0.3)
        assert rec.poll() is None
    assert rec.returncode == 0
    year = time.strftime("%Y")
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == [f"drive-{year}.lcmlog.00", f"drive-{year}.lcmlog.01"]
    assert [d for _, d in events(tmp_path / files[0])] == first
    assert [d for _, d in events(tmp_path / files[1])] == second


def test_split_mb_starts_a_new_file_when_one_is_full(tmp_path, bus_url):
    with LiveProcesses() as live:
        live.start([RECORDER, "--quiet", "--lcm-url", bus_url, "--split-mb", "0.01", "-o", tmp_path / "d.lcmlog"])
        time.sleep(0.5)
        sent = publish_bursts(bus_url, 3, 100)
        time.sleep(0.3)
    files = sorted(tmp_path.iterdir())
    # 300 events of 133 bytes (LCM's 28-byte header, the channel, the data): 39 KB, in files that
    # end with the event that reaches 0.01 MB.
    assert len(files) == 4, [f.name for f in files]
    assert all(f.stat().st_size < 0.01 * 2**20 + 133 for f in files)
    assert [d for f in files for _, d in events(f)] == sent


def test_a_disk_short_of_the_quota_and_bad_options_are_refused_in_one_line(tmp_path):
    for args, code, says in ((["--disk-quota", "1000000TB"], 1, "less than --disk-quota"),
                             (["--disk-quota", "2XB"], 2, "is not a size"),
                             (["--split-mb", "1GB"], 2, "is not a number of MB"),
                             (["--no-such-flag"], 2, "--no-such-flag")):
        r = subprocess.run([RECORDER, *args, "-o", tmp_path / "logs" / "d.lcmlog"], capture_output=True, text=True,
                           timeout=30)
        assert r.returncode == code, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("roadprofile-recorder: ") and says in lines[0], r.stderr
        assert not (tmp_path / "logs").exists(), "nothing written"
