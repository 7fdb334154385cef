"""Estimator accuracy against the simulated plant's truth: scenarios x seeds x modes.

For each scenario and seed: the plant writes a log, roadprofile-estimator replays it once per mode,
and the scorer compares each output with SIM_TRUTH. Prints a table of medians over the seeds (with
the worst seed) and returns the raw numbers for the JSON results.

    python -m roadprofile.bench.accuracy --seeds 10
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from roadprofile.lcm_util import binary, lcm_env
from roadprofile.scoring import score_log

BUMP_AT_M = 30.0
BUMP = (BUMP_AT_M, BUMP_AT_M + 0.35)

# name -> (sim arguments, scored bump or None, the targets for the default mode[, the plant's
# vehicle keys scaled by these factors, the estimator keeping the config's])
# The specification of the plant's ideal sensors (sim --ideal: no noise, offset or drift), for the
# estimator's config: a hundredth of config/paper_halfcar.yaml's datasheet figures. Not zero: a
# Kalman filter told that a sensor is exact divides by its zero variance. Only mode kalman reads
# the sensors section (the GPS's figure is the estimator section's, which the default mode reads
# too: it stays).
IDEAL_SENSOR_SPECS = {
    "sensors.accel_noise_density_mps2_per_rthz": 2.45e-5, "sensors.accel_bias_sigma_mps2": 5e-4,
    "sensors.accel_bias_drift_mps2_per_rts": 5e-6, "sensors.gyro_noise_density_radps_per_rthz": 2e-6,
    "sensors.gyro_bias_sigma_radps": 1.7e-5, "sensors.gyro_bias_drift_radps_per_rts": 2e-7,
    "sensors.laser_noise_m": 1e-6,
}
SCENARIOS = {
    "bump 10 km/h": (["--road", "bump", "--speed-kph", "10"], BUMP, dict(after_bump_rms_mm=2.0, bump_height_error_mm=1.5, position_drift_10m_cm=8, level_after_bump_mm=2.0)),
    "bump 30 km/h": (["--road", "bump", "--speed-kph", "30"], BUMP, dict(after_bump_rms_mm=0.8, bump_height_error_mm=0.5, position_drift_10m_cm=4, level_after_bump_mm=0.8)),
    "bump 60 km/h": (["--road", "bump", "--speed-kph", "60"], BUMP, dict(after_bump_rms_mm=0.5, bump_height_error_mm=0.5, position_drift_10m_cm=3, level_after_bump_mm=0.5)),
    "ISO C 500 m 50 km/h": (["--road", "iso-C", "--speed-kph", "50", "--road-length-m", "500"], None, dict(rms_mm=0.6, preview_rms_mm=1.0, rms_91m_mm=1.0)),
    # What bounds the 91 m band: the pitch gyro's white noise. No road-fixed sensor sees the
    # body's pitch against gravity over seconds, so the angle random walk the gyro integrates
    # tilts the profile (its height error is the tilt integrated over the distance). The same
    # row with a gyro ten times quieter (plant and datasheet figure alike). No target.
    "ISO C 500 m 50 km/h, gyro 10x quieter": (["--road", "iso-C", "--speed-kph", "50", "--road-length-m", "500"], None, {},
                                              {}, {"sensors.gyro_noise_density_radps_per_rthz": 2e-5},
                                              {"simulation.gyro_noise_density_radps_per_rthz": 2e-5}),
    # Robustness: a poor road (ISO 8608 class D, four times class C's roughness), 300 m at 40 km/h.
    # The body pitches by up to 20 mrad at its modes, about a flat-road speed reference that
    # cannot know it. No target.
    "ISO D 300 m 40 km/h": (["--road", "iso-D", "--speed-kph", "40", "--road-length-m", "300"], None, {}),
    "braking 3 m/s^2 from 40 km/h": (["--road", "bump", "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"], BUMP,
                                     dict(rms_mm=0.5, bump_height_error_mm=0.5, position_drift_10m_cm=8, level_after_bump_mm=0.8)),
    # Robustness: the plant's car is not the config's. No target; the row shows what the estimator
    # loses when the braking load transfer is 10 % off (braking_gain.hpp learns it from the gyro).
    "braking, plant CG 10 % higher": (["--road", "bump", "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"],
                                      BUMP, {}, {"cg_height_m": 1.1}),
    # Robustness: the braking starts with the drive (40 -> 10 km/h at 3 m/s^2 from 0.01 s), before
    # the first GPS sample arrives and inside the start-up warm-up. No target (the car is at
    # 10 km/h at the bump).
    "braking from the start, 40 to 10 km/h": (["--road", "bump", "--speed-kph", "40", "--brake-mps2", "3",
                                               "--brake-at-s", "0.01", "--to-kph", "10"], BUMP, {}),
    # Robustness: a 2 m x 100 m hill (grade up to 6.3 %) from 100 m on. The whole car pitches with
    # the grade, which neither suspension model sees: gravity along the x accelerometer.
    "hill 2 m over 100 m, 30 km/h": (["--road", "hill+bump", "--speed-kph", "30"], BUMP, dict(position_drift_10m_cm=4)),
    # Robustness, open work: a long hill, 20 m over 1500 m (grade up to 4.2 %), from 100 m
    # on. Its grade changes too slowly for the pitch filters to tell it from their flat-road
    # reference, so g times the grade goes into the speed filter's x accelerometer.
    "long hill 20 m over 1500 m, 30 km/h": (["--road", "hill+bump", "--hill-length-m", "1500", "--hill-height-m", "20",
                                             "--speed-kph", "30", "--duration-s", "210"], BUMP, dict(position_drift_10m_cm=4)),
    # Robustness: a stop and go (30 km/h, 3 m/s^2 to a stop at 6 s, 5 s standing, 2 m/s^2 back),
    # with the braking target for position.
    "stop and go, 30 km/h": (["--road", "bump", "--speed-kph", "30", "--brake-mps2", "3", "--brake-at-s", "6",
                              "--stand-s", "5", "--accel-mps2", "2", "--duration-s", "30"], BUMP,
                             dict(position_drift_10m_cm=8)),
    # Robustness: a 10 Hz GPS, 0.1 s late (a sample arrives with the next one's instant), for the
    # plant and the estimator alike.
    "bump 30 km/h, 10 Hz GPS": (["--road", "bump", "--speed-kph", "30"], BUMP,
                                dict(after_bump_rms_mm=0.8, bump_height_error_mm=0.5, position_drift_10m_cm=4),
                                {}, {"speed_rate_hz": 10.0}),
    # Robustness: the IMU's case pitched 1 deg against the body (plant only): its x accelerometer
    # reads 0.17 m/s^2 more, 3.4 sigma of the estimator's narrow offset prior (speed_mixture.hpp).
    "bump 30 km/h, IMU pitched 1 deg": (["--road", "bump", "--speed-kph", "30"], BUMP, dict(position_drift_10m_cm=4),
                                        {}, {}, {"imu_pitch_misalignment_deg": 1.0}),
    # The same IMU with its offset calibrated: estimator.accel_x_offset_mps2 is -g sin(1 deg), what
    # roadprofile-calibrate writes for it (the sensor's own random offset is still unknown).
    "bump 30 km/h, IMU pitched 1 deg, offset calibrated": (["--road", "bump", "--speed-kph", "30"], BUMP,
                                                           dict(position_drift_10m_cm=4),
                                                           {}, {"accel_x_offset_mps2": -0.17115},
                                                           {"imu_pitch_misalignment_deg": 1.0}),
    # The same IMU while braking at 3 m/s^2, where its z axis reads a_x sin(1 deg) = 0.05 m/s^2:
    # with only the x offset calibrated, and with the mount's pitch in the config
    # (sensors.imu_pitch_deg, what roadprofile-calibrate --imu writes). No target.
    "braking 3 m/s^2, IMU pitched 1 deg, offset calibrated": (
        ["--road", "bump", "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"], BUMP, {},
        {}, {"estimator.accel_x_offset_mps2": -0.17115}, {"imu_pitch_misalignment_deg": 1.0}),
    "braking 3 m/s^2, IMU pitched 1 deg, pitch in the config": (
        ["--road", "bump", "--speed-kph", "40", "--brake-mps2", "3", "--brake-at-s", "1.5"], BUMP, {},
        {}, {"sensors.imu_pitch_deg": 1.0}, {"imu_pitch_misalignment_deg": 1.0}),
    # Robustness: the estimator starts while the car stands (5 s), as after switching on in a real
    # car, then the car accelerates at 2 m/s^2 to 30 km/h: the 30 km/h targets.
    "bump 30 km/h from standing": (["--road", "bump", "--speed-kph", "0", "--accel-mps2", "2", "--brake-at-s", "5",
                                    "--to-kph", "30"], BUMP,
                                   dict(after_bump_rms_mm=0.8, bump_height_error_mm=0.5, position_drift_10m_cm=4)),
    # Ideal sensors (the plant's --ideal), described as such to the estimator: mode kalman's
    # noise model is the sensors' specification (IDEAL_SENSOR_SPECS).
    "ideal bump 30 km/h": (["--road", "bump", "--speed-kph", "30", "--ideal"], BUMP,
                           dict(rms_mm=0.1, after_bump_rms_mm=0.1, level_after_bump_mm=0.1), {}, IDEAL_SENSOR_SPECS),
    "ideal ISO C 50 km/h": (["--road", "iso-C", "--speed-kph", "50", "--road-length-m", "200", "--ideal"], None,
                            dict(rms_mm=0.1, rms_91m_mm=0.1), {}, IDEAL_SENSOR_SPECS),
}
# Mode kalman --offline (the smoother) against the kalman targets, with the issue's own where it has one.
OFFLINE_TARGETS = {"ISO C 500 m 50 km/h": dict(rms_91m_mm=0.5)}
MODES = ("paper", "complementary", "offline", "kalman", "kalman-offline")
# How each mode is run: the estimator's flags.
MODE_FLAGS = {"paper": ["--mode", "paper"], "complementary": ["--mode", "complementary"],
              "offline": ["--mode", "complementary", "--offline"], "kalman": ["--mode", "kalman"],
              "kalman-offline": ["--mode", "kalman", "--offline"]}
METRICS = ("rms_mm", "after_bump_rms_mm", "bump_height_error_mm", "position_drift_10m_cm", "rms_91m_mm",
           "level_after_bump_mm")


def edited_config(workdir: Path, config: str | None, name: str, new_values: dict) -> str:
    """A copy of the config (default: the paper's) with the numeric value of each key in
    new_values replaced by new_values[key](old value), written to workdir/name."""
    from roadprofile.config import default_config_path
    text = Path(config or default_config_path()).read_text()
    for key, new in new_values.items():
        # "section.key" is the key in that top-level section; a bare key is its first in the file.
        section, _, leaf = key.rpartition(".")
        begin = 0
        if section:
            top = re.search(rf"^{section}:", text, re.M)
            if not top:
                raise KeyError(f"{section} is not a section of the config")
            begin = top.end()
        m = re.compile(rf"^(\s*{leaf}:\s*)([-0-9.eE+]+)", re.M).search(text, begin)
        if not m:
            raise KeyError(f"{key} is not a key of the config")
        text = text[:m.start(2)] + repr(new(float(m.group(2)))) + text[m.end(2):]
    out = workdir / name
    out.write_text(text)
    return str(out)


def scaled_vehicle_config(workdir: Path, config: str | None, factors: dict) -> str:
    """A copy of the config with some vehicle keys scaled (for the plant only)."""
    return edited_config(workdir, config, "plant_" + "_".join(f"{k}x{f}" for k, f in factors.items()) + ".yaml",
                         {k: (lambda old, f=f: old * f) for k, f in factors.items()})


def config_with(workdir: Path, config: str | None, values: dict) -> str:
    """A copy of the config with some keys set (for the plant and the estimator alike)."""
    name = "_".join(f"{k}={v}" for k, v in values.items())
    if len(name) > 200:  # a file name has at most 255 bytes
        name = hashlib.sha1(name.encode()).hexdigest()
    return edited_config(workdir, config, f"config_{name}.yaml", {k: (lambda old, v=v: v) for k, v in values.items()})


def scenario_parts(name: str):
    """(sim arguments, scored bump, targets, plant factors, values for both, values for the plant)."""
    args, bump, targets, *extra = SCENARIOS[name]
    extra += [None] * (3 - len(extra))
    return (args, bump, targets, *extra)


def plant_log(workdir: Path, name: str, args: list[str], seed: int, config: str | None, plant_factors=None,
              both_values=None, plant_values=None) -> tuple[Path, str | None]:
    """Runs the plant for one scenario and seed: (its log, the config the estimator must use)."""
    log = workdir / f"{abs(hash(name))}_{seed}.lcmlog"
    cmd = [sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--seed", str(seed),
           "--bump-at-m", str(BUMP_AT_M), *args]
    if both_values:
        config = config_with(workdir, config, both_values)
    plant_config = scaled_vehicle_config(workdir, config, plant_factors) if plant_factors else config
    if plant_values:
        plant_config = edited_config(workdir, plant_config, "plant_" + "_".join(f"{k}={v}" for k, v in plant_values.items())
                                     + ".yaml", {k: (lambda old, v=v: v) for k, v in plant_values.items()})
    if plant_config:
        cmd += ["--config", plant_config]
    subprocess.run(cmd, check=True)
    return log, config


def run_case(workdir: Path, name: str, args: list[str], seed: int, bump, config: str | None, plant_factors=None,
             both_values=None, plant_values=None):
    log, config = plant_log(workdir, name, args, seed, config, plant_factors, both_values, plant_values)
    out = {}
    for mode in MODES:
        o = workdir / f"{log.stem}.{mode}.lcmlog"
        cmd = [binary("roadprofile-estimator"), "--quiet", *MODE_FLAGS[mode], "--replay", str(log), "--output", str(o)]
        if config:
            cmd += ["--config", config]
        subprocess.run(cmd, check=True, env=lcm_env())
        s = score_log(str(o), bump=bump)
        out[mode] = {sid: asdict(v) for sid, v in s["lasers"].items()}
        out[mode]["preview_rms_mm"] = s["preview_rms_mm"]
        o.unlink()
    log.unlink()
    return out


def summarise(results: dict) -> dict:
    """name -> mode -> metric -> (median, worst) over seeds and lasers (worst laser per seed)."""
    table = {}
    for name, runs in results.items():
        table[name] = {}
        for mode in ("raw",) + MODES:
            src = MODES[0] if mode == "raw" else mode
            row = {}
            for metric in METRICS + ("preview_rms_mm",):
                per_seed = []
                for r in runs:
                    if metric == "preview_rms_mm":
                        if mode == "raw":
                            continue
                        v = r[src]["preview_rms_mm"]
                    else:
                        key = {"rms_mm": "raw_rms_mm", "after_bump_rms_mm": "raw_after_bump_rms_mm"}.get(metric) if mode == "raw" else metric
                        if key is None:
                            continue
                        vals = [r[src][sid][key] for sid in r[src] if sid != "preview_rms_mm"]
                        vals = [v for v in vals if v is not None]
                        v = max(vals) if vals else None
                    if v is not None:
                        per_seed.append(v)
                if per_seed:
                    row[metric] = (float(np.median(per_seed)), float(np.max(per_seed)))
            table[name][mode] = row
    return table


def format_table(table: dict, seeds: int) -> str:
    head = ("| scenario | mode | RMS mm | after-bump RMS mm | bump height err mm | position drift / 10 m cm "
            "| RMS 91 m band mm | level after bump mm | preview RMS mm |\n"
            "|---|---|---|---|---|---|---|---|---|")
    lines = [f"Median over {seeds} seed(s), worst laser per seed; (worst seed in brackets). "
             "Errors high-passed at 20 m wavelength.", "", head]
    for name, modes in table.items():
        target = SCENARIOS[name][2]
        for mode, row in modes.items():
            cells = []
            for metric in METRICS + ("preview_rms_mm",):
                if metric not in row:
                    cells.append("-")
                    continue
                med, worst = row[metric]
                t = target.get(metric)
                if mode == "kalman-offline":
                    t = OFFLINE_TARGETS.get(name, {}).get(metric, t)
                mark = ""
                if mode in ("complementary", "kalman", "kalman-offline") and t is not None:
                    mark = " ✓" if (med <= t and worst <= 2 * t) else " ✗"
                if mode == "offline" and metric in modes.get("complementary", {}):
                    # At least as accurate as the default mode (at the printed resolution)?
                    default = modes["complementary"][metric][0]
                    mark = " =" if round(med, 2) == round(default, 2) else (" ✓" if med < default else " ✗")
                cells.append(f"{med:.2f} ({worst:.2f}){mark}")
            lines.append(f"| {name} | {mode} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("✓/✗: modes complementary, kalman and kalman-offline against the issues' targets (median <= target, "
                 "no seed worse than twice it); for offline (complementary --offline): better (✓), the same (=) or worse (✗) "
                 "than the default mode's median.")
    return "\n".join(lines)


def select_modes(parser: argparse.ArgumentParser, text: str) -> None:
    """Runs only the modes of a --modes list (comma-separated), in MODE_FLAGS' order."""
    global MODES
    unknown = set(text.split(",")) - set(MODE_FLAGS)
    if unknown:
        parser.error(f"--modes: unknown mode(s) {', '.join(sorted(unknown))} (use {', '.join(MODE_FLAGS)})")
    MODES = tuple(m for m in MODE_FLAGS if m in text.split(","))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=10, help="seeds per scenario (default 10)")
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--scenario", action="append", help="run only these scenarios (name substring)")
    p.add_argument("--config", help="config for plant and estimator (default: the paper's)")
    p.add_argument("--json", help="write the raw and summarised numbers here")
    p.add_argument("--modes", help="comma-separated modes to run (default: all of " + ",".join(MODES) + ")")
    a = p.parse_args(argv)
    names = [n for n in SCENARIOS if not a.scenario or any(s in n for s in a.scenario)]
    if a.modes:
        select_modes(p, a.modes)
    results = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            args, bump, _, plant, both, plant_values = scenario_parts(name)
            results[name] = []
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                results[name].append(run_case(Path(tmp), name, args, seed, bump, a.config, plant, both, plant_values))
                print(f"  {name}: seed {seed} done ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    table = summarise(results)
    print(format_table(table, a.seeds))
    if a.json:
        Path(a.json).write_text(json.dumps(dict(seeds=a.seeds, table=table, runs=results), indent=1))
    return table


if __name__ == "__main__":
    main()
