"""Calibration Monte Carlo: how well roadprofile-calibrate recovers laser 2's geometry.

For each seed: the plant drives over the bump at 20 and 40 km/h with the true geometry (the
config's); the calibration starts from the config perturbed by 3 degrees and 5 cm (signs drawn at
random, stated uncertainties widened to cover that); the errors are compared with the reported
1-sigma. Also: one pass alone, and the estimator's laser-2 profile with the true, calibrated and
perturbed geometry.

    python -m roadprofile.bench.calibration --runs 50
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


def perturbed_config(text: str, d_angle_deg: float, d_ahead_m: float, laser="LASER_2") -> str:
    """The config with one laser's beam angle and position moved, and sigmas that cover the move."""
    i = text.index(f"sensor_id: {laser}")
    head, tail = text[:i], text[i:]

    def bump(t, key, delta):
        j = t.index(key + ":")
        k = t.index("\n", j)
        value = float(t[j + len(key) + 1:k].split("#")[0])
        return t[:j] + f"{key}: {value + delta:.6f}" + t[k:]
    tail = bump(tail, "beam_angle_from_vertical_deg", d_angle_deg)
    tail = bump(tail, "ahead_of_front_axle_m", d_ahead_m)
    for key, value in (("beam_angle_sigma_deg", 5.0), ("ahead_of_front_axle_sigma_m", 0.1), ("mount_height_sigma_m", 0.02)):
        j = tail.index(key + ":")
        k = tail.index("\n", j)
        tail = tail[:j] + f"{key}: {value}" + tail[k:]
    return head + tail


def simulate(tmp: Path, seed: int, speed: float) -> Path:
    log = tmp / f"s{seed}_{speed:g}.lcmlog"
    subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--road", "bump",
                    "--bump-at-m", str(BUMP[0]), "--speed-kph", str(speed), "--seed", str(seed)], check=True)
    return log


BODY_ESTIMATE = "complementary"


def calibrate(tmp: Path, config: Path, logs) -> dict | None:
    out = tmp / "cal.json"
    r = subprocess.run([binary("roadprofile-calibrate"), "--quiet", "--body-estimate", BODY_ESTIMATE, "--config", str(config), "--output",
                        str(tmp / "calibrated.yaml"), "--json", str(out), *map(str, logs)],
                       capture_output=True, text=True, env=lcm_env())
    if r.returncode != 0:
        print(f"  refused: {r.stderr.strip()}", file=sys.stderr)
        return None
    return json.loads(out.read_text())


def laser2_rms(tmp: Path, config: Path, log: Path) -> float:
    out = tmp / "est.lcmlog"
    subprocess.run([binary("roadprofile-estimator"), "--quiet", "--config", str(config), "--replay", str(log),
                    "--output", str(out)], check=True, env=lcm_env())
    s = score_log(str(out), bump=BUMP)["lasers"]["LASER_2"]
    return s.rms_mm


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--first-seed", type=int, default=100)
    p.add_argument("--body-estimate", choices=("complementary", "kalman"), default="complementary",
                   help="roadprofile-calibrate --body-estimate (default complementary); the estimator's "
                        "profiles run in the same mode")
    a = p.parse_args(argv)
    truth_text = Path(default_config_path()).read_text()
    truth_text = re.sub(r"(?m)^(\s*mode:\s*)\w+", rf"\g<1>{a.body_estimate}", truth_text, count=1)
    global BODY_ESTIMATE
    BODY_ESTIMATE = a.body_estimate
    true = np.array([np.radians(19.6), 0.61, 0.45])
    rng = np.random.default_rng(0)
    rows, single, prof = [], [], []
    t0 = time.perf_counter()
    solve_times = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        true_cfg = tmp / "true.yaml"
        true_cfg.write_text(truth_text)
        for run in range(a.runs):
            seed = a.first_seed + run
            logs = [simulate(tmp, seed, 20.0), simulate(tmp, seed, 40.0)]
            cfg = tmp / "perturbed.yaml"
            cfg.write_text(perturbed_config(truth_text, 3.0 * rng.choice([-1, 1]), 0.05 * rng.choice([-1, 1])))
            ts = time.perf_counter()
            r = calibrate(tmp, cfg, logs)
            solve_times.append(time.perf_counter() - ts)
            if r is None:
                rows.append(None)
                continue
            err = np.array(r["solved"][:3]) - true
            rows.append((err, np.array(r["sigma"][:3])))
            one = calibrate(tmp, cfg, logs[:1])
            if one is not None:
                single.append(np.array(one["solved"][:3]) - true)
            if run < 5:
                prof.append((laser2_rms(tmp, true_cfg, logs[1]),
                             laser2_rms(tmp, tmp / "calibrated.yaml", logs[1]), laser2_rms(tmp, cfg, logs[1])))
            print(f"  run {run + 1}/{a.runs} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    ok = [x for x in rows if x is not None]
    errs = np.array([e for e, _ in ok])
    sig = np.array([s for _, s in ok])
    inside = np.mean(np.abs(errs) <= 3 * sig, axis=0)
    med = np.median(np.abs(errs), axis=0)
    worst = np.max(np.abs(errs), axis=0)
    one = np.array(single)
    res = dict(runs=a.runs, converged=len(ok),
               median_abs_error=dict(angle_deg=float(np.degrees(med[0])), ahead_mm=float(med[1] * 1e3), height_mm=float(med[2] * 1e3)),
               worst_abs_error=dict(angle_deg=float(np.degrees(worst[0])), ahead_mm=float(worst[1] * 1e3), height_mm=float(worst[2] * 1e3)),
               inside_3_sigma=dict(angle=float(inside[0]), ahead=float(inside[1]), height=float(inside[2])),
               single_pass_median_abs_error=dict(angle_deg=float(np.degrees(np.median(np.abs(one[:, 0])))),
                                                 ahead_mm=float(np.median(np.abs(one[:, 1])) * 1e3),
                                                 height_mm=float(np.median(np.abs(one[:, 2])) * 1e3)) if len(one) else None,
               profile_rms_mm=dict(true=float(np.median([x[0] for x in prof])), calibrated=float(np.median([x[1] for x in prof])),
                                   perturbed=float(np.median([x[2] for x in prof]))),
               median_solve_s=float(np.median(solve_times)))
    print(format_result(res))
    return res


def format_result(r: dict) -> str:
    m, w, i = r["median_abs_error"], r["worst_abs_error"], r["inside_3_sigma"]
    lines = [f"Calibration, {r['runs']} seeded runs (two passes, 20 and 40 km/h, start 3 deg and 5 cm off): "
             f"{r['converged']} converged",
             "",
             "| | beam angle | mount position | mount height |",
             "|---|---|---|---|",
             f"| target | 0.2 deg | 5 mm | 1 mm |",
             f"| median error | {m['angle_deg']:.3f} deg | {m['ahead_mm']:.2f} mm | {m['height_mm']:.2f} mm |",
             f"| worst error | {w['angle_deg']:.3f} deg | {w['ahead_mm']:.2f} mm | {w['height_mm']:.2f} mm |",
             f"| inside reported 3-sigma (target 95 %) | {100 * i['angle']:.0f} % | {100 * i['ahead']:.0f} % | {100 * i['height']:.0f} % |"]
    s = r.get("single_pass_median_abs_error")
    if s:
        lines.append(f"| one pass (20 km/h) median error | {s['angle_deg']:.3f} deg | {s['ahead_mm']:.2f} mm | {s['height_mm']:.2f} mm |")
    pr = r["profile_rms_mm"]
    lines += ["", f"Laser-2 profile RMS at 40 km/h (median of 5): true geometry {pr['true']:.3f} mm, calibrated "
              f"{pr['calibrated']:.3f} mm, perturbed {pr['perturbed']:.3f} mm.",
              f"Median solve time (two passes, process start included): {1e3 * r['median_solve_s']:.0f} ms."]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
