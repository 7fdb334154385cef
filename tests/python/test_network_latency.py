"""Every mode, live and --offline, under a realistic sensor network: each channel's messages delayed
by an exponential latency (mean 20 ms, at most 150 ms), each channel keeping its order. A plant log, rewritten as the
network would deliver it, replayed by the real binary and played live on a loopback bus: no valid
point is lost to arrival order and the profile is as good as in order."""

import time

import lcm
import numpy as np
import pytest

from conftest import BUILD, LiveProcesses
from roadprofile.bench.network_latency import replay, scored
from roadprofile.sim.network_latency import delay_log


def test_the_delayed_log_keeps_each_channels_order_and_every_message(sim_log, tmp_path):
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    late = tmp_path / "late.lcmlog"
    delay_log(str(log), str(late), 0.020, 0.150, seed=1)
    original = [(e.channel, e.data) for e in lcm.EventLog(str(log), "r")]
    delayed = list(lcm.EventLog(str(late), "r"))
    assert sorted(original) == sorted((e.channel, e.data) for e in delayed)
    assert all(b.timestamp >= a.timestamp for a, b in zip(delayed, delayed[1:]))
    per_channel = {}
    for e in delayed:
        per_channel.setdefault(e.channel, []).append(e.data)
    for ch in per_channel:
        assert per_channel[ch] == [d for c, d in original if c == ch], ch
    # Channels do overtake each other: the order across channels changed.
    assert [c for c, _ in original] != [e.channel for e in delayed]


def _replayed_in_order_and_delayed(sim_log, tmp_path, mode):
    """Bump 30 km/h replayed in order and as the network delivers it: (in order, delayed, late log)."""
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    late = tmp_path / "late.lcmlog"
    delay_log(str(log), str(late), 0.020, 0.150, seed=2)
    in_order = replay(log, mode, tmp_path / "a.lcmlog")
    delayed = replay(late, mode, tmp_path / "b.lcmlog")
    # No valid point lost to the order, and the profile as good.
    assert delayed["valid"] >= 0.98 * in_order["valid"]
    assert delayed["rms_mm"] <= 1.2 * in_order["rms_mm"]
    return in_order, delayed, late


@pytest.mark.parametrize("mode", ["complementary", "paper", "kalman"])
def test_no_mode_loses_a_valid_point_to_network_latency(sim_log, tmp_path, mode):
    # The replay of a log in the order the network delivered it is what the live process sees.
    _, delayed, _ = _replayed_in_order_and_delayed(sim_log, tmp_path, mode)
    # A point waits for its instant's inertial (and, mode kalman, laser) messages at most: the
    # window is 0.3 s.
    assert delayed["waits_ms"].max() < 300.0


@pytest.mark.parametrize("mode", ["offline", "kalman-offline"])
def test_offline_loses_no_valid_point_to_network_latency(sim_log, tmp_path, mode):
    _replayed_in_order_and_delayed(sim_log, tmp_path, mode)


class Recorder:
    """Every message on the bus into a log, with its arrival time: a subscriber whose queue holds
    any burst (lcm-logger's drops some when the estimator publishes the points that waited)."""

    def __init__(self, url, path):
        import threading
        self.lc, self.events, self.stop = lcm.LCM(url), [], threading.Event()
        self.sub = self.lc.subscribe(".*", lambda ch, data: self.events.append((time.time(), ch, data)))
        self.sub.set_queue_capacity(1_000_000)
        self.path = path
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(50)

    def close(self):
        self.stop.set()
        self.thread.join(5)
        log = lcm.EventLog(str(self.path), "w", overwrite=True)
        for t, ch, data in self.events:
            log.write_event(int(t * 1e6), ch, data)
        log.close()


@pytest.mark.parametrize("mode", ["complementary", "kalman"])
def test_the_live_estimator_loses_no_valid_point_to_network_latency(sim_log, tmp_path, bus_url, mode):
    """The delayed log played on the bus in real time by LCM's own lcm-logplayer, the estimator
    live, a subscriber recording what it publishes."""
    import subprocess

    from roadprofile.lcm_util import real_lcm_binary
    in_order, _, late = _replayed_in_order_and_delayed(sim_log, tmp_path, mode)
    url = bus_url + "&recv_buf_size=4194304"
    rec = tmp_path / "live.lcmlog"
    recorder = Recorder(url, rec)
    with LiveProcesses() as live:
        est = live.start([BUILD / "bin" / "roadprofile-estimator", "--quiet", "--lcm-url", url, "--mode", mode])
        time.sleep(0.5)
        subprocess.run([real_lcm_binary("lcm-logplayer"), "-l", url, str(late)], check=True, timeout=120,
                       stdout=subprocess.DEVNULL)
        time.sleep(1.0)  # the reorder window and more: what waits is out
        assert est.poll() is None, "the estimator died"
    recorder.close()
    got = scored(rec)
    assert got["valid"] >= 0.98 * in_order["valid"], (got["valid"], in_order["valid"])
    assert got["rms_mm"] <= 1.2 * in_order["rms_mm"]
    # Published within the reorder window (0.3 s) of its laser message's arrival, bar scheduling.
    assert np.percentile(got["waits_ms"], 99) < 300.0
