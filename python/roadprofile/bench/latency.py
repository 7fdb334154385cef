"""Live latency and CPU of roadprofile-estimator on loopback: a simulated drive's sensor channels
(the paper's rates: two lasers, IMU and corners at 200 Hz, GPS at 5 Hz; not the simulator's
truth) are published at real time; for every laser message the time from its publication to the
arrival of its ROAD_PROFILE is measured (median, p99, max), and the estimator's CPU time over the
run is read from /proc, with the context switches of its threads. Three configurations: as started
by default (both threads on the core it starts on, as with --cpu N), not pinned at all (--cpu any),
and without the kernel channel filter (--no-socket-filter, LCM alone). The floor, in the same run:
the same messages through rp-bus-floor, the estimator's LCM I/O (subscriptions, queues, kernel
filter, decoding, a ROAD_PROFILE per laser message) without the estimation; the estimator's
figures are printed as ratios to it. Each is run --repeats times, interleaved,
because on a shared machine one run's CPU figure varies by 10-20 %: the CPU is the median of the
runs, the latencies are pooled.

    python -m roadprofile.bench.latency [--seconds 30] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import select
import time

import numpy as np

from roadprofile.lcm_util import binary, decode_any, isolated_url, lcm_env


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def context_switches(pid: int) -> int:
    """Voluntary context switches of all the process's threads (each is a wake-up)."""
    total = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/status") as f:
            for line in f:
                if line.startswith("voluntary_ctxt_switches:"):
                    total += int(line.split()[1])
    return total


SENSOR_CHANNELS = ("LASER_1", "LASER_2", "IMU", "CORNER_ACCEL", "VEHICLE_SPEED")


def main(argv=None) -> dict:
    import lcm
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=30.0, help="length of each run (default 30)")
    p.add_argument("--repeats", type=int, default=3, help="runs per configuration (default 3)")
    p.add_argument("--mode", help="estimator mode (default: the config's)")
    p.add_argument("--default-only", action="store_true", help="only the default configuration (pinned, filtered)")
    a = p.parse_args(argv)
    mode = ["--mode", a.mode] if a.mode else []
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "drive.lcmlog")
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", log, "--road", "iso-C",
                        "--road-length-m", "1000", "--speed-kph", "50", "--duration-s", str(a.seconds)], check=True)
        events = [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(log, "r") if e.channel in SENSOR_CHANNELS]
    configs = {"default": mode, "unpinned": mode + ["--cpu", "any"], "no_filter": mode + ["--no-socket-filter"]}
    if a.default_only:
        configs = {"default": mode}
    runs: dict = {k: [] for k in list(configs) + ["floor"]}
    for i in range(a.repeats):
        for k in runs:
            cmd = [binary("rp-bus-floor")] if k == "floor" else [binary("roadprofile-estimator"), "--quiet", *configs[k]]
            runs[k].append(measure(events, cmd))
            print(f"  live run {i + 1}/{a.repeats} {k}: CPU {runs[k][-1]['cpu_percent_of_one_core']:.2f} %", file=sys.stderr)
    out = {k: combine(v) for k, v in runs.items()}
    floor = out.pop("floor")
    res = dict(out["default"], unpinned=out.get("unpinned"), no_filter=out.get("no_filter"), floor=floor,
               p99_ratio_to_floor=out["default"]["p99_us"] / max(floor["p99_us"], 1e-9),
               cpu_ratio_to_floor=out["default"]["cpu_percent_of_one_core"] / max(floor["cpu_percent_of_one_core"], 1e-9))
    names = {"default": "default (one core)", "unpinned": "not pinned at all (--cpu any)",
             "no_filter": "without the kernel channel filter (--no-socket-filter)"}
    for k, r in out.items():
        print(f"live latency, laser message to its ROAD_PROFILE on loopback, {names[k]} ({r['samples']} samples, "
              f"{r['lost']} lost): median {r['median_us']:.0f} us, p99 {r['p99_us']:.0f} us, max {r['max_us']:.0f} us "
              f"(target p99 < 1000 us); estimator CPU {r['cpu_percent_of_one_core']:.2f} % of one core, median of "
              f"{r['runs']} runs ({r['cpu_min']:.2f}-{r['cpu_max']:.2f}; target < 2 %); "
              f"{r['wakeups_per_s']:.0f} thread wake-ups/s. The measuring process shares the cores.")
    print(f"live floor (rp-bus-floor: the same LCM I/O, no estimation; {floor['samples']} samples, {floor['lost']} lost): "
          f"median {floor['median_us']:.0f} us, p99 {floor['p99_us']:.0f} us, CPU {floor['cpu_percent_of_one_core']:.2f} % "
          f"of one core. Default estimator against it: p99 {res['p99_ratio_to_floor']:.2f}x, "
          f"CPU {res['cpu_ratio_to_floor']:.2f}x.")
    return res


def combine(runs: list) -> dict:
    lat = np.concatenate([r.pop("latencies_us") for r in runs])
    cpu = [r["cpu_percent_of_one_core"] for r in runs]
    return dict(runs=len(runs), samples=int(lat.size), lost=int(sum(r["lost"] for r in runs)),
                median_us=float(np.median(lat)), p99_us=float(np.percentile(lat, 99)), max_us=float(lat.max()),
                cpu_percent_of_one_core=float(np.median(cpu)), cpu_min=float(min(cpu)), cpu_max=float(max(cpu)),
                wakeups_per_s=float(np.median([r["wakeups_per_s"] for r in runs])))


def measure(events, cmd) -> dict:
    """Publishes the events at real time to the process cmd (with --lcm-url added) and measures it."""
    import lcm
    url = isolated_url() + "&recv_buf_size=4194304"
    est = subprocess.Popen([*cmd, "--lcm-url", url], start_new_session=True, env=lcm_env())
    time.sleep(0.5)
    sent: dict = {}
    got: dict = {}
    rx = lcm.LCM(url)

    def on_profile(ch, data):
        m = decode_any(data)
        got[(m.sensor_id, m.utime)] = time.perf_counter()
    rx.subscribe("ROAD_PROFILE", on_profile)
    tx = lcm.LCM(url)

    def wait_until(t):
        # Receive while waiting: one thread, so that the interpreter lock cannot delay either side.
        while True:
            left = t - time.perf_counter()
            if left <= 0:
                return
            r, _, _ = select.select([rx.fileno()], [], [], min(left, 0.01))
            if r:
                rx.handle()
    cpu0, ctx0, wall0 = cpu_seconds(est.pid), context_switches(est.pid), time.perf_counter()
    t_start, first = time.perf_counter(), events[0][0]
    for ts, ch, data in events:
        wait_until(t_start + (ts - first) / 1e6)
        if ch in ("LASER_1", "LASER_2"):
            m = decode_any(data)
            sent[(m.sensor_id, m.utime)] = time.perf_counter()
        tx.publish(ch, data)
    wait_until(time.perf_counter() + 0.3)
    cpu1, ctx1, wall1 = cpu_seconds(est.pid), context_switches(est.pid), time.perf_counter()
    os.killpg(est.pid, signal.SIGINT)
    est.wait(10)
    lat = np.array([got[k] - sent[k] for k in sent if k in got]) * 1e6
    res = dict(latencies_us=lat, lost=len(sent) - int(lat.size),
               cpu_percent_of_one_core=100.0 * (cpu1 - cpu0) / (wall1 - wall0),
               wakeups_per_s=(ctx1 - ctx0) / (wall1 - wall0))
    return res


if __name__ == "__main__":
    main()
