"""IMU mounting Monte Carlo: how well `roadprofile-calibrate --imu` recovers the IMU's pitch.

For each run: the plant's IMU is pitched on its mount by a random angle (uniform within +-2 deg),
and the car stands 10 s, accelerates at 2 m/s^2 to 30 km/h and drives on over 200 m of ISO C
road; the calibration starts from the config (pitch 0) and its error is compared with the
reported 1-sigma. For the first runs also: mode kalman braking at 3 m/s^2 over the bump with the
same IMU, with the true pitch in the config, the calibrated config, and the pitch left at 0.

    python -m roadprofile.bench.imu_calibration --runs 50
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from roadprofile.config import default_config_path
from roadprofile.lcm_util import binary, lcm_env
from roadprofile.scoring import score_log

BUMP = (30.0, 30.35)
TARGET_DEG = 0.05


def _with(text: str, key: str, value: float) -> str:
    out, n = re.subn(rf"(?m)^(\s*{key}:\s*)[-0-9.eE+]+", rf"\g<1>{value!r}", text, count=1)
    if n != 1:
        raise KeyError(key)
    return out


def _sim(tmp: Path, plant: Path, seed: int, args: list[str], name: str) -> Path:
    log = tmp / f"{name}_{seed}.lcmlog"
    subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(plant), "--output", str(log),
                    "--seed", str(seed), *args], check=True)
    return log


def _braking_rms(tmp: Path, config: Path, log: Path) -> float:
    out = tmp / "est.lcmlog"
    subprocess.run([binary("roadprofile-estimator"), "--quiet", "--mode", "kalman", "--config", str(config), "--replay",
                    str(log), "--output", str(out)], check=True, env=lcm_env())
    return max(s.rms_mm for s in score_log(str(out), bump=BUMP)["lasers"].values())


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--first-seed", type=int, default=300)
    p.add_argument("--profile-runs", type=int, default=5, help="runs that also score the braking profile (default 5)")
    p.add_argument("--json", help="write the numbers here")
    a = p.parse_args(argv)
    base = Path(default_config_path()).read_text()
    rng = np.random.default_rng(1)
    err, sig, times, prof, refused = [], [], [], [], []
    drive = ["--road", "iso-C", "--road-length-m", "200", "--speed-kph", "0", "--accel-mps2", "2", "--brake-at-s", "10",
             "--to-kph", "30"]
    braking = ["--road", "bump", "--bump-at-m", str(BUMP[0]), "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"]
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        nominal = tmp / "nominal.yaml"
        nominal.write_text(base)
        for run in range(a.runs):
            seed = a.first_seed + run
            true_deg = float(rng.uniform(-2.0, 2.0))
            plant = tmp / "plant.yaml"
            plant.write_text(_with(base, "imu_pitch_misalignment_deg", true_deg))
            log = _sim(tmp, plant, seed, drive, "drive")
            t = time.perf_counter()
            r = subprocess.run([binary("roadprofile-calibrate"), "--imu", "--quiet", "--config", str(nominal), "--output",
                                str(tmp / "cal.yaml"), "--json", str(tmp / "cal.json"), str(log)],
                               capture_output=True, text=True, env=lcm_env())
            times.append(time.perf_counter() - t)
            if r.returncode != 0:
                refused.append(r.stderr.strip())
                print(f"  run {run}: {r.stderr.strip()}", file=sys.stderr)
                continue
            j = json.loads((tmp / "cal.json").read_text())
            err.append(np.degrees(j["imu_pitch_rad"]) - true_deg)
            sig.append(np.degrees(j["imu_pitch_sigma_rad"]))
            if run < a.profile_runs:
                blog = _sim(tmp, plant, seed, braking, "braking")
                told = tmp / "told.yaml"
                told.write_text(_with(base, "imu_pitch_deg", true_deg))
                prof.append((_braking_rms(tmp, told, blog), _braking_rms(tmp, tmp / "cal.yaml", blog),
                             _braking_rms(tmp, nominal, blog)))
            print(f"  run {run}: true {true_deg:+.3f} deg, error {err[-1]:+.4f} (sigma {sig[-1]:.4f})", file=sys.stderr)
    e, s = np.abs(np.array(err)), np.array(sig)
    res = dict(runs=a.runs, solved=len(err), refused=refused, median_error_deg=float(np.median(e)),
               worst_error_deg=float(e.max()), within_3_sigma=float(np.mean(e <= 3 * s)), median_sigma_deg=float(np.median(s)),
               median_solve_s=float(np.median(times)), braking_rms_mm=prof)
    print(f"IMU mounting pitch, {a.runs} runs (10 s standing, 2 m/s^2 to 30 km/h, 200 m of ISO C; pitch uniform "
          f"within +-2 deg): {len(err)} solved; error median {res['median_error_deg']:.3f} deg, worst "
          f"{res['worst_error_deg']:.3f} (target {TARGET_DEG}, worst within twice it); truth within 3 sigma in "
          f"{100 * res['within_3_sigma']:.0f} % of runs (median sigma {res['median_sigma_deg']:.3f} deg); "
          f"{res['median_solve_s']:.2f} s per calibration (the process, reading the log included)")
    if prof:
        pr = np.array(prof)
        print(f"mode kalman braking at 3 m/s^2 with the same IMU, {len(prof)} runs, RMS mm (median): true pitch in the "
              f"config {np.median(pr[:, 0]):.3f}, calibrated {np.median(pr[:, 1]):.3f}, left at 0 {np.median(pr[:, 2]):.3f}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
