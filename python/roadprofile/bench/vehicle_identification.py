"""The car's own model: how well `roadprofile-calibrate --vehicle` finds another car.

For each run the plant drives another car: each parameter the data can determine (pitch inertia,
CG position and height, front and rear suspension stiffness and damping, tyre stiffness) is the
config's times 1 +- 10-20 % (sign and size drawn per run). The identification gets three drives
of that car from the nominal config: 200 m of ISO C at 30 km/h, 200 m at 50 km/h, and 200 m at
50 km/h braking at 3 m/s^2 to 10 km/h. Its values are compared with the car's and with their
reported 1-sigma. Then a drive it did not see, the accuracy bench's braking row (3 m/s^2 from
40 km/h over the bump), is scored with the estimator given the nominal config, the identified
one, and the true car's.

    python -m roadprofile.bench.vehicle_identification --runs 10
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

KEYS = ("pitch_inertia_kgm2", "cg_to_front_axle_m", "front_suspension_stiffness_npm", "rear_suspension_stiffness_npm",
        "front_suspension_damping_nspm", "rear_suspension_damping_nspm", "cg_height_m", "tyre_stiffness_npm")
BUMP = (30.0, 30.35)
TARGET_PARAM = 0.10      # each identified parameter within 10 % (or the truth within 3 sigma)
TARGET_PROFILE = 0.15    # braking RMS and bump height error within 15 % of the true car's
CALIBRATION_DRIVES = {
    "ISO C 30 km/h": ["--road", "iso-C", "--road-length-m", "200", "--speed-kph", "30"],
    "ISO C 50 km/h": ["--road", "iso-C", "--road-length-m", "200", "--speed-kph", "50"],
    "ISO C braking": ["--road", "iso-C", "--road-length-m", "200", "--speed-kph", "50", "--brake-mps2", "3",
                      "--brake-at-s", "5", "--to-kph", "10"],
}
SCORED = ["--road", "bump", "--bump-at-m", str(BUMP[0]), "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"]


def scaled_config(text: str, factors: dict[str, float]) -> str:
    """The config's text with each vehicle key multiplied by its factor (comments kept)."""
    for key, f in factors.items():
        m = re.search(rf"(?m)^(\s*{key}:\s*)([-0-9.eE+]+)", text)
        if m is None:
            raise KeyError(key)
        text = text[:m.start(2)] + repr(float(m.group(2)) * f) + text[m.end(2):]
    return text


def _sim(plant: Path, log: Path, seed: int, args: list[str]) -> Path:
    subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", str(plant), "--output", str(log),
                    "--seed", str(seed), *args], check=True)
    return log


def _score(tmp: Path, config: Path, log: Path, mode: str) -> tuple[float, float]:
    """(RMS, bump height error), mm, worst laser."""
    out = tmp / "est.lcmlog"
    subprocess.run([binary("roadprofile-estimator"), "--quiet", "--mode", mode, "--config", str(config), "--replay",
                    str(log), "--output", str(out)], check=True, env=lcm_env())
    lasers = score_log(str(out), bump=BUMP)["lasers"].values()
    return max(s.rms_mm for s in lasers), max(s.bump_height_error_mm for s in lasers)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=500)
    p.add_argument("--modes", default="complementary,kalman", help="estimator modes scored (default: complementary,kalman)")
    p.add_argument("--json", help="write the numbers here")
    a = p.parse_args(argv)
    modes = a.modes.split(",")
    base = Path(default_config_path()).read_text()
    rng = np.random.default_rng(7)
    rel_err, in3, times, refused = [], [], [], []
    prof = {m: [] for m in modes}  # per run: (nominal, identified, true) x (rms, bump)
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        nominal = tmp / "nominal.yaml"
        nominal.write_text(base)
        for run in range(a.runs):
            seed = a.first_seed + 10 * run
            factors = {k: float(1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(0.10, 0.20)) for k in KEYS}
            plant = tmp / "car.yaml"
            plant.write_text(scaled_config(base, factors))
            logs = [_sim(plant, tmp / f"cal{i}.lcmlog", seed + i, args) for i, args in enumerate(CALIBRATION_DRIVES.values())]
            t = time.perf_counter()
            r = subprocess.run([binary("roadprofile-calibrate"), "--vehicle", "--quiet", "--config", str(nominal),
                                "--output", str(tmp / "identified.yaml"), "--json", str(tmp / "id.json"), *map(str, logs)],
                               capture_output=True, text=True, env=lcm_env())
            times.append(time.perf_counter() - t)
            if r.returncode != 0:
                refused.append(r.stderr.strip())
                print(f"  run {run}: {r.stderr.strip()}", file=sys.stderr)
                continue
            j = json.loads((tmp / "id.json").read_text())
            truth = np.array([n * factors[k] for k, n in zip(j["keys"], j["nominal"])])
            solved, sigma = np.array(j["solved"]), np.array(j["sigma"])
            rel_err.append(solved / truth - 1.0)
            in3.append(np.abs(solved - truth) <= 3.0 * sigma)
            scored = _sim(plant, tmp / "scored.lcmlog", seed + 7, SCORED)
            for m in modes:
                prof[m].append([_score(tmp, c, scored, m) for c in (nominal, tmp / "identified.yaml", plant)])
            worst = max(abs(e) for e in rel_err[-1])
            print(f"  run {run}: worst parameter error {100 * worst:.1f} %; " + "; ".join(
                f"{m} braking RMS {prof[m][-1][0][0]:.3f} / {prof[m][-1][1][0]:.3f} / {prof[m][-1][2][0]:.3f} mm"
                for m in modes) + " (nominal / identified / true car)", file=sys.stderr)
    e = np.abs(np.array(rel_err))
    res = dict(runs=a.runs, solved=len(rel_err), refused=refused, keys=list(KEYS),
               median_error=np.median(e, axis=0).tolist(), worst_error=e.max(axis=0).tolist(),
               within_target_or_3_sigma=np.mean((e <= TARGET_PARAM) | np.array(in3), axis=0).tolist(),
               within_3_sigma=np.mean(np.array(in3), axis=0).tolist(), median_solve_s=float(np.median(times)),
               errors=np.array(rel_err).tolist(),  # per run, identified / true - 1
               profile={m: prof[m] for m in modes})
    print(f"\nThe car's model from three 200 m drives (ISO C at 30 and 50 km/h, one braking at 3 m/s^2), {a.runs} runs, "
          f"each parameter 10-20 % off the config: {len(rel_err)} solved, {np.median(times):.2f} s per identification "
          f"(the process, reading the logs included)")
    print("| parameter | error median % | worst % | within 10 % or 3 sigma | truth within 3 sigma |")
    print("|---|---|---|---|---|")
    for i, k in enumerate(KEYS):
        print(f"| {k} | {100 * res['median_error'][i]:.2f} | {100 * res['worst_error'][i]:.2f} | "
              f"{100 * res['within_target_or_3_sigma'][i]:.0f} % | {100 * res['within_3_sigma'][i]:.0f} % |")
    print("\nA braking drive the identification did not see (3 m/s^2 from 40 km/h over the bump), median over the runs, "
          "worst laser; the ratio to the true car's in brackets (target: within 15 %):")
    print("| mode | quantity | nominal config | identified | true car |")
    print("|---|---|---|---|---|")
    for m in modes:
        pr = np.array(prof[m])  # runs x config x (rms, bump)
        if not pr.size:
            continue
        for q, name in ((0, "RMS mm"), (1, "bump height error mm")):
            med = np.median(pr[:, :, q], axis=0)
            print(f"| {m} | {name} | {med[0]:.3f} ({med[0] / med[2]:.2f}) | {med[1]:.3f} ({med[1] / med[2]:.2f}) | "
                  f"{med[2]:.3f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
