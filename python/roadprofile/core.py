"""The C++ estimator core in Python: run it over a log and get numpy arrays back.

    from roadprofile.core import run_log
    out = run_log("drive.lcmlog")            # default config and mode
    out["LASER_1"]["height_m"]                # compensated heights, one per laser sample

Messages are fed in log order exactly as roadprofile-estimator --replay feeds them, so the results
are identical (a test checks it).
"""

from __future__ import annotations

import numpy as np

from roadprofile import _core
from roadprofile.config import Config, default_config_path
from roadprofile.lcm_util import DecodeError, decode_any

Estimator = _core.Estimator
FIELDS = ("utime", "distance_m", "height_m", "raw_height_m", "body_heave_m", "body_pitch_rad", "valid")


def run_log(path: str, config_path: str | None = None, mode: str = "", diagnostics: bool = False) -> dict:
    """Feed every sensor message of the log to a fresh estimator; per laser id, arrays of FIELDS.

    With diagnostics, also arrays of the internal model's heave and pitch at each laser sample.
    """
    import lcm
    config_path = config_path or default_config_path()
    cfg = Config(config_path)
    est = Estimator(config_path, mode)
    imu_ch, corner_ch, speed_ch = (cfg.sensors[k] for k in ("imu_channel", "corner_accel_channel", "speed_channel"))
    laser_ch = {l["channel"]: i for i, l in enumerate(cfg.lasers)}
    ids = [l["sensor_id"] for l in cfg.lasers]
    rows = {sid: {f: [] for f in FIELDS + (("model_heave_m", "model_pitch_rad") if diagnostics else ())} for sid in ids}
    def take(p, i):
        r = rows[ids[i]]
        for f in FIELDS:
            r[f].append(p[f])
        if diagnostics:
            r["model_heave_m"].append(est.model_heave_m)
            r["model_pitch_rad"].append(est.model_pitch_rad)

    for ev in lcm.EventLog(path, "r"):
        ch = ev.channel
        if ch not in (imu_ch, corner_ch, speed_ch) and ch not in laser_ch:
            continue
        try:
            m = decode_any(ev.data)
        except DecodeError:
            continue
        if ch == imu_ch and hasattr(m, "gyro_radps"):
            est.add_imu(m.utime, m.accel_mps2, m.gyro_radps)
        elif ch == corner_ch and hasattr(m, "wheel_mps2"):
            est.add_corner_accel(m.utime, m.body_mps2, m.wheel_mps2)
        elif ch == speed_ch and hasattr(m, "speed_mps"):
            est.add_speed(m.utime, m.speed_mps, m.valid)
        elif ch in laser_ch and hasattr(m, "distance_m") and hasattr(m, "sensor_id"):
            est.add_laser(m.utime, laser_ch[ch], m.distance_m, m.valid)
        # The points come when they are ready (a laser sample may wait for the inertial data of
        # its instant), after any message.
        for p in est.points():
            take(p, p["laser_index"])
    est.finish()
    for p in est.points():
        take(p, p["laser_index"])
    return {sid: {f: np.array(v, dtype=np.int64 if f == "utime" else (bool if f == "valid" else float))
                  for f, v in r.items()} for sid, r in rows.items()}


__all__ = ["Estimator", "run_log", "default_config_path"]
