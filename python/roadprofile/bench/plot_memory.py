"""Peak memory and time of `roadprofile plot` on a long log (issue #22: an hour of log under
500 MB), against its floor in the same run: a bare read of the same log with LCM's reader (every
event, nothing kept).

    python -m roadprofile.bench.plot_memory --minutes 60
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from roadprofile.lcm_util import binary, lcm_env

FLOOR = """
import lcm, sys
log = lcm.EventLog(sys.argv[1], "r")
while log.read_next_event() is not None:
    pass
"""


def peak(cmd) -> tuple[float, float]:
    """(peak resident MB, wall seconds) of a command, from GNU time."""
    t0 = time.monotonic()
    r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True, env=lcm_env())
    if r.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed: {r.stderr[-500:]}")
    kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr).group(1))
    return kb / 1024, time.monotonic() - t0


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=60.0, help="length of the drive (default 60)")
    a = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        raw, est = Path(tmp) / "drive.lcmlog", Path(tmp) / "est.lcmlog"
        km = 50.0 * a.minutes / 60.0
        subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "-q", "-o", str(raw), "--road", "iso-C",
                        "--road-length-m", str(1000 * km + 200), "--speed-kph", "50", "--duration-s",
                        str(60 * a.minutes)], check=True)
        subprocess.run([binary("roadprofile-estimator"), "-q", "--replay", str(raw), "-o", str(est)], check=True,
                       env=lcm_env())
        raw.unlink()
        size_mb = est.stat().st_size / 1e6
        floor_mb, floor_s = peak([sys.executable, "-c", FLOOR, str(est)])
        plot_mb, plot_s = peak([sys.executable, "-m", "roadprofile.cli", "plot", "-q", str(est), "-o",
                                str(Path(tmp) / "plots")])
    res = dict(minutes=a.minutes, log_mb=size_mb, plot_peak_mb=plot_mb, plot_s=plot_s, floor_peak_mb=floor_mb,
               floor_s=floor_s)
    print(f"roadprofile plot on {a.minutes:g} min of log ({size_mb:.0f} MB): peak {plot_mb:.0f} MB resident "
          f"(target < 500 MB for an hour), {plot_s:.0f} s; floor (a bare read of the log): {floor_mb:.0f} MB, "
          f"{floor_s:.0f} s; plot against it: {plot_mb / floor_mb:.1f}x the memory, {plot_s / floor_s:.1f}x the time")
    return res


if __name__ == "__main__":
    main()
