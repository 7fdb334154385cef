"""Filter consistency of mode kalman: its own variance of the body's heave and pitch against the
plant's truth. For each IMU step, the normalised estimation error squared e^2 / sigma^2 of heave
and of pitch (expectation 1 each for a consistent filter), over the drive after its first 2 s.
Heave is taken about its mean over the drive and pitch as it is: the level the heave is counted
from is the estimator's start, not the plant's.

    python -m roadprofile.bench.consistency --seeds 3
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import lcm
import numpy as np

from roadprofile import _core
from roadprofile.bench.accuracy import BUMP_AT_M, IDEAL_SENSOR_SPECS, config_with
from roadprofile.config import default_config_path
from roadprofile.lcm_util import decode_any

# The ideal rows tell the estimator its sensors are ideal, as the accuracy bench's do.
ROWS = {
    "bump 30 km/h": (["--road", "bump", "--speed-kph", "30"], False),
    "ISO C 200 m 50 km/h": (["--road", "iso-C", "--speed-kph", "50", "--road-length-m", "200"], False),
    "ideal bump 30 km/h": (["--road", "bump", "--speed-kph", "30", "--ideal"], True),
    "ideal ISO C 200 m 50 km/h": (["--road", "iso-C", "--speed-kph", "50", "--road-length-m", "200", "--ideal"], True),
}


def nees(log: str, config: str) -> dict:
    est = _core.Estimator(config, "kalman")
    truth, rows = {}, []
    events = list(lcm.EventLog(log, "r"))
    for ev in events:
        if ev.channel == "SIM_TRUTH":
            m = decode_any(ev.data)
            truth[m.utime] = (m.body_heave_m, m.body_pitch_rad)
    t0 = None
    for ev in events:
        try:
            m = decode_any(ev.data)
        except Exception:  # noqa: BLE001 - not ours
            continue
        if ev.channel == "IMU":
            est.add_imu(m.utime, m.accel_mps2, m.gyro_radps)
        elif ev.channel == "CORNER_ACCEL":
            est.add_corner_accel(m.utime, m.body_mps2, m.wheel_mps2)
            k = est.kalman_state()
            if m.utime in truth and k is not None:
                t0 = m.utime if t0 is None else t0
                rows.append((m.utime - t0, k["x"][0], k["sigma"][0], k["x"][1], k["sigma"][1], *truth[m.utime]))
        elif ev.channel == "VEHICLE_SPEED":
            est.add_speed(m.utime, m.speed_mps, m.valid)
        elif ev.channel.startswith("LASER_"):
            est.add_laser(m.utime, int(ev.channel.rsplit("_", 1)[1]) - 1, m.distance_m, m.valid)
        est.points()
    a = np.array(rows)
    a = a[a[:, 0] > 2e6]
    eh = a[:, 1] - a[:, 5]
    eh -= eh.mean()
    ep = a[:, 3] - a[:, 6]
    return dict(heave=float(np.mean((eh / a[:, 2]) ** 2)), pitch=float(np.mean((ep / a[:, 4]) ** 2)),
                heave_err_mm=float(np.std(eh) * 1e3), heave_sigma_mm=float(np.median(a[:, 2]) * 1e3),
                pitch_err_mrad=float(np.sqrt(np.mean(ep ** 2)) * 1e3), pitch_sigma_mrad=float(np.median(a[:, 4]) * 1e3))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--config", default=default_config_path())
    a = p.parse_args(argv)
    lines = ["| row | heave NEES | pitch NEES | heave error / sigma mm | pitch error / sigma mrad |", "|---|---|---|---|---|"]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (args, ideal) in ROWS.items():
            config = config_with(Path(tmp), a.config, IDEAL_SENSOR_SPECS) if ideal else a.config
            res = []
            for seed in range(1, a.seeds + 1):
                log = Path(tmp) / "c.lcmlog"
                subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--seed",
                                str(seed), "--bump-at-m", str(BUMP_AT_M), "--config", a.config, *args], check=True)
                res.append(nees(str(log), config))
                log.unlink()
            med = {k: float(np.median([r[k] for r in res])) for k in res[0]}
            out[name] = med
            lines.append(f"| {name} | {med['heave']:.2f} | {med['pitch']:.2f} | {med['heave_err_mm']:.3f} / "
                         f"{med['heave_sigma_mm']:.3f} | {med['pitch_err_mrad']:.3f} / {med['pitch_sigma_mrad']:.3f} |")
    text = (f"Median over {a.seeds} seed(s); a consistent filter has NEES 1 (the issue asks for within a factor "
            "of 2).\n\n" + "\n".join(lines))
    print(text)
    return dict(rows=out, markdown=text)


if __name__ == "__main__":
    main()
