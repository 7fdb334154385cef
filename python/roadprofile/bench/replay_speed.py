"""Replay throughput of roadprofile-estimator on one core, log reading and writing included:
a 10-minute simulated drive (all channels) replayed several times; prints messages per second
as median and spread over the runs.

    python -m roadprofile.bench.replay_speed [--minutes 10] [--runs 5]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from roadprofile.lcm_util import binary, lcm_env


def count_events(path: str) -> int:
    import lcm
    return sum(1 for _ in lcm.EventLog(path, "r"))


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=10.0)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--mode", help="estimator mode (default: the config's)")
    a = p.parse_args(argv)
    mode = ["--mode", a.mode] if a.mode else []
    seconds = a.minutes * 60
    with tempfile.TemporaryDirectory() as tmp:
        log, out = os.path.join(tmp, "in.lcmlog"), os.path.join(tmp, "out.lcmlog")
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", log, "--road", "iso-C",
                        "--road-length-m", str(seconds * 50 / 3.6 + 50), "--speed-kph", "50",
                        "--duration-s", str(seconds)], check=True)
        n = count_events(log)
        rates, floor = [], []
        for _ in range(a.runs):
            # The floor, in the same run: a bare read-and-write copy of the same log.
            t0 = time.perf_counter()
            subprocess.run(["taskset", "-c", "0", binary("rp-log-copy"), log, out], check=True, env=lcm_env())
            floor.append(n / (time.perf_counter() - t0))
            t0 = time.perf_counter()
            subprocess.run(["taskset", "-c", "0", binary("roadprofile-estimator"), "--quiet", *mode, "--replay", log,
                            "--output", out], check=True, env=lcm_env())
            rates.append(n / (time.perf_counter() - t0))
    r = np.array(rates)
    res = dict(messages=n, median_msgs_per_s=float(np.median(r)), min_msgs_per_s=float(r.min()),
               max_msgs_per_s=float(r.max()), runs=a.runs, mode=a.mode or "config",
               floor_msgs_per_s=float(np.median(floor)), ratio_to_floor=float(np.median(r) / np.median(floor)))
    print(f"replay ({res['mode']} mode): {n} input messages ({seconds:.0f} s of driving), {a.runs} runs on one core: median "
          f"{res['median_msgs_per_s']:,.0f} msg/s (min {res['min_msgs_per_s']:,.0f}, max {res['max_msgs_per_s']:,.0f}); "
          f"target >= 500,000; {res['ratio_to_floor']:.2f} of a bare copy of the same log "
          f"({res['floor_msgs_per_s']:,.0f} msg/s, rp-log-copy)")
    return res


if __name__ == "__main__":
    main()
