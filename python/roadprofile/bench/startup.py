"""Where in time a drive's height error sits: the scored error (20 m high-passed, as in the
accuracy benchmark) as an RMS per second after the estimator's first valid sample, for each seed
of one scenario, in the default mode.

    python -m roadprofile.bench.startup [--scenario "ideal ISO C"] [--seeds 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from roadprofile.bench.accuracy import BUMP_AT_M, SCENARIOS
from roadprofile.lcm_util import binary, lcm_env
from roadprofile.logio import profile_arrays, read_log, truth_arrays
from roadprofile.scoring import highpass_distance, match_truth


def error_by_second(out_log: str, sensor_id: str, seconds: int) -> list[float]:
    log = read_log(out_log)
    prof = profile_arrays(log.channel("ROAD_PROFILE"), sensor_id)
    truth = truth_arrays(log.channel("SIM_TRUTH"), sensor_id)
    sel, ti = match_truth(prof, truth)
    foot = truth["footprint_distance_m"][ti]
    grid, hp = highpass_distance(foot, prof["height_m"][sel] - truth["road_height_m"][ti])
    t_s = np.interp(grid, foot, (prof["utime"][sel] - prof["utime"][sel][0]) * 1e-6)
    second = np.floor(t_s).astype(int)
    return [float(np.sqrt(np.mean(hp[second == k] ** 2))) * 1e3 if (second == k).any() else float("nan")
            for k in range(seconds)]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="ideal ISO C", help="accuracy scenario (name substring; default ideal ISO C)")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seconds", type=int, default=10, help="seconds after the start to show (default 10)")
    a = p.parse_args(argv)
    names = [n for n in SCENARIOS if a.scenario in n]
    if not names:
        p.error(f"no scenario matches '{a.scenario}'; scenarios: {', '.join(SCENARIOS)}")
    name = names[0]
    args = SCENARIOS[name][0]
    print(f"{name}: RMS (mm) of the 20 m high-passed height error, second by second after the start (LASER_1)")
    print("seed  " + " ".join(f"{k:>2d}-{k + 1:<2d}" for k in range(a.seconds)))
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, a.seeds + 1):
            log, out = Path(tmp) / f"{seed}.lcmlog", Path(tmp) / f"{seed}.out.lcmlog"
            subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--seed", str(seed),
                            "--bump-at-m", str(BUMP_AT_M), *args], check=True)
            subprocess.run([binary("roadprofile-estimator"), "--quiet", "--replay", str(log), "--output", str(out)],
                           check=True, env=lcm_env())
            row = error_by_second(str(out), "LASER_1", a.seconds)
            print(f"{seed:4d}  " + " ".join(f"{v:5.2f}" for v in row))


if __name__ == "__main__":
    main()
