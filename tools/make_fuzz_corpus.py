#!/usr/bin/env python3
"""Writes the fuzzers' seed corpus (tests/fuzz/corpus/) from a short simulated drive: message
sequences in the fuzz_estimator_messages format ([channel byte][length byte][bytes]) and small
LCM logs for fuzz_log_reader. Run from the repository with the venv's Python."""

import subprocess
import sys
import tempfile
from pathlib import Path

import lcm

CHANNELS = ["IMU", "CORNER_ACCEL", "VEHICLE_SPEED", "LASER_1", "LASER_2", "ROAD_PROFILE"]


def main():
    root = Path(__file__).resolve().parents[1]
    out_m, out_l = root / "tests/fuzz/corpus/messages", root / "tests/fuzz/corpus/logs"
    out_m.mkdir(parents=True, exist_ok=True)
    out_l.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "d.lcmlog"
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(log), "--road", "bump",
                        "--bump-at-m", "3", "--speed-kph", "30", "--duration-s", "1.5", "--seed", "5"], check=True)
        events = [e for e in lcm.EventLog(str(log), "r") if e.channel in CHANNELS]
    for n, (a, b) in enumerate([(0, 120), (120, 600), (600, 1400)]):
        blob = bytearray()
        for e in events[a:b]:
            blob += bytes([CHANNELS.index(e.channel), len(e.data)]) + e.data
        (out_m / f"drive{n}.bin").write_bytes(bytes(blob))
        w = lcm.EventLog(str(out_l / f"drive{n}.lcmlog"), "w", overwrite=True)
        for e in events[a:b][:300]:
            w.write_event(e.timestamp, e.channel, e.data)
        w.close()
    print(f"wrote {out_m} and {out_l}")


if __name__ == "__main__":
    main()
