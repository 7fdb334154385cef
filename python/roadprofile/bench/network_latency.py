"""Sensor-network latency: the same drives in order and with each sensor channel's messages
delayed by an exponential latency (mean 20 ms, at most 150 ms; a channel keeps its order), per
estimator mode. Prints how many of the in-order run's valid points are still valid, the height
RMS against the in-order run's, and how long a laser message waits from its arrival to its
ROAD_PROFILE (data time: the replay stamps each output with the arrival of the message that
made it ready).

    python -m roadprofile.bench.network_latency --seeds 3
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import lcm
import numpy as np

from roadprofile.bench.accuracy import BUMP, BUMP_AT_M, MODE_FLAGS
from roadprofile.lcm_util import binary, decode_any, lcm_env
from roadprofile.scoring import score_log
from roadprofile.sim.network_latency import delay_log


def arrival_to_publish_ms(path: str) -> np.ndarray:
    """For every ROAD_PROFILE point: its publish time minus its laser message's arrival (ms)."""
    arrival, waits = {}, []
    for ev in lcm.EventLog(path, "r"):
        if ev.channel.startswith("LASER_") or ev.channel == "ROAD_PROFILE":
            try:
                m = decode_any(ev.data)
            except Exception:  # noqa: BLE001 - other projects' messages
                continue
            key = (m.sensor_id, m.utime)
            if ev.channel == "ROAD_PROFILE":
                if key in arrival:
                    waits.append((ev.timestamp - arrival[key]) / 1e3)
            else:
                arrival[key] = ev.timestamp
    return np.array(waits)


def replay(log: Path, mode: str, out: Path) -> dict:
    subprocess.run([binary("roadprofile-estimator"), "--quiet", *MODE_FLAGS[mode], "--replay", str(log),
                    "--output", str(out)], check=True, env=lcm_env())
    return scored(out)


def scored(out: Path) -> dict:
    """Of an estimator's output log (a replay's, or a live recording): the valid points, the
    worst laser's height RMS (mm) and each point's wait from its laser message's arrival (ms)."""
    s = score_log(str(out), bump=BUMP)
    valid = sum(round(v.valid_fraction * v.samples) for v in s["lasers"].values())
    rms = max(v.rms_mm for v in s["lasers"].values())
    return dict(valid=valid, rms_mm=rms, waits_ms=arrival_to_publish_ms(str(out)))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=3, help="seeds of the bump 30 km/h drive (default 3)")
    p.add_argument("--modes", default="complementary,offline,kalman,kalman-offline",
                   help="estimator modes (default complementary,offline,kalman,kalman-offline; offline is the "
                   "default mode's --offline)")
    p.add_argument("--mean-ms", type=float, default=20.0, help="mean latency per message (default 20 ms)")
    p.add_argument("--cap-ms", type=float, default=150.0, help="largest latency (default 150 ms)")
    a = p.parse_args(argv)
    modes = a.modes.split(",")
    rows = {m: [] for m in modes}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, a.seeds + 1):
            log, late = Path(tmp) / f"s{seed}.lcmlog", Path(tmp) / f"s{seed}.late.lcmlog"
            subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--seed", str(seed),
                            "--bump-at-m", str(BUMP_AT_M), "--road", "bump", "--speed-kph", "30"], check=True)
            delay_log(str(log), str(late), a.mean_ms / 1e3, a.cap_ms / 1e3, seed)
            for m in modes:
                rows[m].append((replay(log, m, Path(tmp) / "o.lcmlog"), replay(late, m, Path(tmp) / "ol.lcmlog")))
            print(f"  seed {seed} done", file=sys.stderr)
    lines = [f"Bump 30 km/h, {a.seeds} seed(s); each channel delayed by an exponential latency of mean {a.mean_ms:g} ms "
             f"(at most {a.cap_ms:g} ms), order within a channel kept (`python -m roadprofile.bench.network_latency`). "
             "Targets: at least 98 % of the valid points kept, RMS within 20 %.\n",
             "| mode | valid points kept | height RMS delayed / in order | arrival to publish median ms | p99 ms |",
             "|---|---|---|---|---|"]
    summary = {}
    for m in modes:
        kept = [d["valid"] / max(1, o["valid"]) for o, d in rows[m]]
        ratio = [d["rms_mm"] / o["rms_mm"] for o, d in rows[m]]
        waits = np.concatenate([d["waits_ms"] for _, d in rows[m]])
        summary[m] = dict(kept_worst=min(kept), rms_ratio_worst=max(ratio), wait_median_ms=float(np.median(waits)),
                          wait_p99_ms=float(np.percentile(waits, 99)))
        # An offline replay has the whole log: how long a point waited says nothing of a live one.
        wait = "- | -" if "offline" in m else f"{np.median(waits):.1f} | {np.percentile(waits, 99):.1f}"
        lines.append(f"| {m} | {100 * min(kept):.1f} % (worst seed) | {max(ratio):.2f} (worst seed) | {wait} |")
    text = "\n".join(lines)
    print(text)
    return dict(summary=summary, markdown=text)


if __name__ == "__main__":
    main()
