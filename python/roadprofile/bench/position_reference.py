"""What the sensors allow for the road position: the worst 10 m position drift (cm per 10 m) of two
reference speed filters run on the plant's own logs, beside the estimator's (default mode, the
accuracy benchmark's cell).

- "GPS mean": a perfect accelerometer (the true speed's changes) and the mean of every GPS sample
  so far, each taken against the true speed change since its instant, used as late as the real
  GPS arrives. For white GPS noise and no accelerometer error it is the best speed at each
  instant: what the GPS noise alone leaves.
- "true pitch": the estimator's speed filter (speed_estimator.hpp: a Kalman filter on speed and
  x-accelerometer offset, the config's noise figures and offset prior, each late GPS sample
  weighed at its own instant and the distance corrected over the lag) fed the plant's own x
  accelerometer with gravity removed through the true body pitch. What is left once the pitch is
  perfect: the accelerometer's offset, learnt from the GPS. It has the filter's one-Gaussian
  prior (not the two-component one of speed_mixture.hpp) and no innovation monitor.

With --synthetic N it also runs N synthetic drives per speed (constant speed, the plant's noise
figures: GPS noise, x-accelerometer offset and noise; the estimator's filter with the true pitch),
over the bump rows' 48 m, at the config's GPS rate and at twice it: the spread of what the seeds
of the table are samples of.

Rows where the car stops are left out (the estimator's standing logic is not in the references),
and so are rows whose plant differs from the config the estimator has (the IMU pitched 1 deg).

    python -m roadprofile.bench.position_reference [--seeds 10] [--first-seed 1] [--scenario SUBSTR ...]
                                                   [--synthetic N]
    python -m roadprofile.bench.position_reference --seeds 0 --synthetic 200   # synthetic drives only
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from roadprofile.bench.accuracy import SCENARIOS, plant_log, scenario_parts
from roadprofile.config import Config
from roadprofile.lcm_util import binary, lcm_env
from roadprofile.logio import read_log
from roadprofile.scoring import position_drift_10m, score_log

GRAVITY_MPS2 = 9.80665


def gps_mean_speed(t_s, v_true, gps_t_s, gps_mps, latency_s):
    """Speed at each instant t_s from a perfect accelerometer and the mean GPS residual so far
    (NaN before the first sample has arrived)."""
    residual = gps_mps - np.interp(gps_t_s, t_s, v_true)
    arrived = np.searchsorted(gps_t_s + latency_s, t_s, side="right")  # samples in by each instant
    mean = np.concatenate([[np.nan], np.cumsum(residual) / np.arange(1, residual.size + 1)])
    return v_true + mean[arrived]


def kalman_speed_distance(t_s, accel_mps2, gps_t_s, gps_mps, latency_s, gps_sigma_mps, accel_density,
                          bias_sigma_mps2, bias_drift, bias_mean_mps2=0.0):
    """The estimator's speed filter (SpeedEstimator, fused, no standing) on these inputs: its speed
    and distance at each instant t_s as it knew them then (NaN before the first GPS sample has
    arrived)."""
    n = t_s.size
    v = np.full(n, np.nan)  # the filter's history: corrected by each late GPS sample
    v_now = np.full(n, np.nan)
    s = np.full(n, np.nan)
    pvv, pvb, pbb = np.zeros(n), np.zeros(n), np.zeros(n)
    r = gps_sigma_mps ** 2
    qa, qb = accel_density ** 2, bias_drift ** 2
    arrival = gps_t_s + latency_s
    # Before the first GPS sample: the accelerometer's integral (the offset's prior mean removed).
    dt_all = np.diff(t_s, prepend=t_s[0])
    integral = np.cumsum((accel_mps2 - bias_mean_mps2) * dt_all)
    g = 0
    have = False
    b = bias_mean_mps2
    for i in range(n):
        if have:
            dt = t_s[i] - t_s[i - 1]
            v[i] = v[i - 1] + (accel_mps2[i] - b) * dt
            pvv[i] = pvv[i - 1] - 2 * dt * pvb[i - 1] + dt * dt * pbb[i - 1] + qa * dt
            pvb[i] = pvb[i - 1] - dt * pbb[i - 1]
            pbb[i] = pbb[i - 1] + qb * dt
            s[i] = s[i - 1] + 0.5 * (max(v[i - 1], 0.0) + max(v[i], 0.0)) * dt
        while g < gps_t_s.size and arrival[g] <= t_s[i]:
            z, tz = gps_mps[g], gps_t_s[g]
            g += 1
            if not have:
                # As the estimator: the first sample is carried to now (and the history before
                # now made speeds) by the accelerometer's integral since its instant, and its
                # speed counts for the distance since the start.
                have = True
                at_sample = np.interp(tz, t_s[:i + 1], integral[:i + 1])
                v[:i + 1] = z + (integral[:i + 1] - at_sample)
                pvv[:i + 1], pvb[:i + 1], pbb[:i + 1] = r, 0.0, bias_sigma_mps2 ** 2
                s[i] = z * (t_s[i] - t_s[0])
                continue
            k = max(0, min(i, int(np.searchsorted(t_s, tz, side="right")) - 1))
            if not np.isfinite(v[k]):
                continue
            f = 0.0 if k == i else (tz - t_s[k]) / (t_s[k + 1] - t_s[k])
            v_then = v[k] + f * (v[k + 1] - v[k]) if k < i else v[k]
            p_vv, p_vb = pvv[k], pvb[k]
            innovation = z - v_then
            sv = p_vv + r
            dv, db = p_vv / sv * innovation, p_vb / sv * innovation
            # Every entry from the sample's instant on, carried there through F (as the estimator).
            j = k if t_s[k] >= tz else k + 1
            lag = t_s[j:i + 1] - tz
            cv = p_vv - lag * p_vb
            v[j:i + 1] += dv - db * lag
            pvv[j:i + 1] -= cv * cv / sv
            pvb[j:i + 1] -= cv * p_vb / sv
            pbb[j:i + 1] -= p_vb * p_vb / sv
            b += db
            lag_now = max(0.0, t_s[i] - tz)
            s[i] += dv * lag_now - 0.5 * db * lag_now ** 2
        v_now[i] = v[i]
    return v_now, s


def references(log: str, config: Config) -> dict | None:
    """Worst 10 m drift (cm) of both references on one plant log; None if the car stops."""
    lg = read_log(log, {"SIM_TRUTH", "IMU", "VEHICLE_SPEED"})
    truth, imu = lg.channel("SIM_TRUTH"), lg.channel("IMU")
    gps = [m for m in lg.channel("VEHICLE_SPEED") if m.valid]
    t0 = truth[0].utime
    tt = (np.array([m.utime for m in truth]) - t0) * 1e-6
    s_true = np.array([m.front_axle_distance_m for m in truth])
    v_true = np.array([m.speed_mps for m in truth])
    pitch = np.array([m.body_pitch_rad for m in truth])
    if v_true.min() < config.estimator["min_speed_mps"]:
        return None
    gt = (np.array([m.utime for m in gps]) - t0) * 1e-6
    gv = np.array([m.speed_mps for m in gps])
    # True pitch: the plant's x accelerometer, f_x = a_x cos(theta) - (z'' + g) sin(theta), with
    # gravity removed through the true pitch (z'' is not in the truth: a second-order term).
    ti = (np.array([m.utime for m in imu]) - t0) * 1e-6
    fx = np.array([m.accel_mps2[0] for m in imu])
    th = np.interp(ti, tt, pitch)
    accel = (fx + GRAVITY_MPS2 * np.sin(th)) / np.cos(th)
    gps_mean, true_pitch = reference_drifts(config, tt, s_true, v_true, ti, accel, gt, gv)
    return {"gps_mean": gps_mean, "true_pitch": true_pitch}


def reference_drifts(config: Config, t_s, s_true, v_true, accel_t_s, accel_mps2, gps_t_s, gps_mps):
    """(GPS mean, true pitch) worst 10 m drift (cm) against the true distance s_true at t_s, the
    Kalman filter fed accel_mps2 at accel_t_s; the GPS and the filter's figures from the config."""
    e = config.estimator
    latency = config.sensors["speed_latency_s"]
    # GPS mean: the distance integrates its speed from the first arrival on.
    v_mean = gps_mean_speed(t_s, v_true, gps_t_s, gps_mps, latency)
    ok = np.isfinite(v_mean)
    s_mean = np.concatenate([[0.0], np.cumsum(0.5 * (v_mean[ok][1:] + v_mean[ok][:-1]) * np.diff(t_s[ok]))])
    _, s_kf = kalman_speed_distance(accel_t_s, accel_mps2, gps_t_s, gps_mps, latency, e["gps_speed_sigma_mps"],
                                    e["accel_noise_density_mps2_per_rthz"], e["accel_bias_sigma_mps2"],
                                    e["accel_bias_drift_mps2_per_rts"], e["accel_x_offset_mps2"])
    ok_kf = np.isfinite(s_kf)
    s_at = np.interp(accel_t_s[ok_kf], t_s, s_true)
    return (position_drift_10m(s_true[ok], s_mean - s_true[ok])[0],
            position_drift_10m(s_at, s_kf[ok_kf] - s_at)[0])


def synthetic_drive(config: Config, speed_mps: float, gps_rate_hz: float, seed: int, length_m: float = 48.0):
    """(GPS mean, true pitch) worst 10 m drift (cm) of one synthetic drive at constant speed."""
    rng = np.random.default_rng(seed)
    sim = config.simulation
    rate = config.sensors["rate_hz"]
    t = np.arange(0.0, length_m / speed_mps, 1.0 / rate)
    v = np.full(t.size, speed_mps)
    accel = (rng.normal(0.0, sim.accel_bias_std_mps2)
             + rng.normal(0.0, sim.accel_noise_density_mps2_per_rthz * np.sqrt(rate / 2.0), t.size))
    gt = np.arange(0.0, t[-1], 1.0 / gps_rate_hz)
    gv = speed_mps + rng.normal(0.0, sim.speed_noise_std_mps, gt.size)
    return reference_drifts(config, t, v * t, v, t, accel, gt, gv)


def synthetic_table(config: Config, drives: int) -> str:
    rate = config.sensors["speed_rate_hz"]
    lines = [f"Synthetic drives ({drives} per line, 48 m at constant speed, the plant's noise figures): worst 10 m "
             "position drift, cm, median (90th percentile).", "",
             "| speed | GPS rate | GPS mean, perfect accelerometer | estimator's speed filter, true pitch |",
             "|---|---|---|---|"]
    for kph in (10, 30, 60):
        for hz in (rate, 2 * rate):
            r = np.array([synthetic_drive(config, kph / 3.6, hz, seed) for seed in range(drives)])
            lines.append(f"| {kph} km/h | {hz:g} Hz | " + " | ".join(
                f"{np.median(r[:, i]):.2f} ({np.percentile(r[:, i], 90):.2f})" for i in (0, 1)) + " |")
    return "\n".join(lines)


def estimator_drift(workdir: Path, log: Path, config: str | None) -> float:
    out = workdir / f"{log.stem}.out.lcmlog"
    cmd = [binary("roadprofile-estimator"), "--quiet", "--replay", str(log), "--output", str(out)]
    if config:
        cmd += ["--config", config]
    subprocess.run(cmd, check=True, env=lcm_env())
    lasers = score_log(str(out), bump=None)["lasers"].values()
    out.unlink()
    return max(s.position_drift_10m_cm for s in lasers)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=10, help="seeds per scenario (default 10; 0: synthetic drives only)")
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--scenario", action="append", help="only these scenarios (name substring; default: every row "
                   "whose plant is the config's and whose car does not stop)")
    p.add_argument("--per-seed", action="store_true", help="print each seed's figures too")
    p.add_argument("--synthetic", type=int, default=0, metavar="N",
                   help="also N synthetic drives per speed and GPS rate (default: none)")
    a = p.parse_args(argv)
    names = [n for n in SCENARIOS if (not a.scenario or any(s in n for s in a.scenario))
             and not scenario_parts(n)[3] and not scenario_parts(n)[5]] if a.seeds > 0 else []
    table = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            args, _, targets, plant, both, plant_values = scenario_parts(name)
            rows = []
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                log, config = plant_log(Path(tmp), name, args, seed, None, plant, both, plant_values)
                ref = references(str(log), Config(config))
                if ref is None:
                    log.unlink()
                    break
                ref["estimator"] = estimator_drift(Path(tmp), log, config)
                log.unlink()
                rows.append(ref)
                if a.per_seed:
                    print(f"  {name} seed {seed}: " + ", ".join(f"{k} {v:.2f}" for k, v in ref.items()), file=sys.stderr)
            print(f"  {name}: done ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
            if rows:
                table[name] = {k: (float(np.median([r[k] for r in rows])), float(max(r[k] for r in rows)))
                               for k in rows[0]} | {"target": targets.get("position_drift_10m_cm")}
    if a.seeds > 0:
        print(format_table(table, a.seeds))
    if a.synthetic:
        table["synthetic"] = synthetic_table(Config(), a.synthetic)
        print("\n" + table["synthetic"])
    return table


def format_table(table: dict, seeds: int) -> str:
    lines = [f"Worst 10 m position drift, cm: median over {seeds} seed(s) (worst seed in brackets).", "",
             "| scenario | target | GPS mean, perfect accelerometer | estimator's speed filter, true pitch | estimator |",
             "|---|---|---|---|---|"]
    for name, r in table.items():
        if name == "synthetic":
            continue
        cells = [f"{r[k][0]:.2f} ({r[k][1]:.2f})" for k in ("gps_mean", "true_pitch", "estimator")]
        lines.append(f"| {name} | {'-' if r['target'] is None else r['target']} | " + " | ".join(cells) + " |")
    if "synthetic" in table:
        lines += ["", table["synthetic"]]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
