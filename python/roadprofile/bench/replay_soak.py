"""Memory of roadprofile-estimator --replay over 24 hours of data against 10 minutes of it.

rp-soak writes the data (the paper's sensor rates; 260 MB of log per hour) to a log in a
temporary directory, the real estimator binary replays it with its log reading and writing, and
its peak resident size and its size at the end (from /proc while it runs) and throughput are compared with a replay of the
first 10 minutes. The log is deleted afterwards.

    python -m roadprofile.bench.replay_soak [--hours 24] [--dir DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

from roadprofile.lcm_util import binary, lcm_env

LOG_BYTES_PER_HOUR = 260e6


def _status_kb(pid: int) -> dict:
    """VmHWM (peak resident) and VmRSS of a running process, in kB; {} once it has exited."""
    try:
        with open(f"/proc/{pid}/status") as f:
            return {k: int(v.split()[0]) for k, v in (l.split(":", 1) for l in f) if k in ("VmHWM", "VmRSS")}
    except (OSError, ValueError):
        return {}


def replay_peak(log: str) -> dict:
    """Replays `log` (the output log, written as usual, goes to /dev/null), reading its memory from
    /proc while it runs. (getrusage of the child would count the forking Python's pages too.)"""
    proc = subprocess.Popen([binary("roadprofile-estimator"), "--replay", log, "--output", os.devnull],
                            stderr=subprocess.PIPE, text=True, env=lcm_env())
    last: dict = {}
    while proc.poll() is None:
        now = _status_kb(proc.pid)
        if now:
            last = now
        time.sleep(0.05)
    stderr = proc.stderr.read()
    if proc.returncode != 0:
        raise RuntimeError(f"replay of {log} failed ({proc.returncode}): {stderr.strip()}")
    m = re.search(r"replayed (\d+) events in ([\d.]+) s \((\d+) events/s\)", stderr)
    return dict(peak_resident_kb=last.get("VmHWM", 0), resident_at_end_kb=last.get("VmRSS", 0), events=int(m.group(1)),
                seconds=float(m.group(2)), events_per_s=int(m.group(3)))


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hours", type=float, default=24.0, help="hours of data in the long replay (default 24)")
    p.add_argument("--dir", default=tempfile.gettempdir(), help="where the log is written (default the temp dir)")
    a = p.parse_args(argv)
    need = LOG_BYTES_PER_HOUR * (a.hours + 1 / 6) * 1.1
    free = shutil.disk_usage(a.dir).free
    if free < need:
        msg = (f"replay soak: needs {need / 1e9:.1f} GB free in {a.dir}, has {free / 1e9:.1f} GB; "
               "choose another place with --dir or fewer --hours")
        print(msg, file=sys.stderr)
        return dict(skipped=msg)
    res = {}
    with tempfile.TemporaryDirectory(dir=a.dir) as tmp:
        log = os.path.join(tmp, "soak.lcmlog")
        for name, hours in (("10 min", 1 / 6), (f"{a.hours:g} h", a.hours)):
            subprocess.run([binary("rp-soak"), "--hours", str(hours), "--output", log], check=True, capture_output=True)
            size = os.path.getsize(log)
            res[name] = dict(replay_peak(log), log_bytes=size)
            os.unlink(log)
            r = res[name]
            print(f"  {name} of data ({size / 1e9:.2f} GB log, {r['events']} events): resident at the end "
                  f"{r['resident_at_end_kb']} kB, peak {r['peak_resident_kb']} kB, {r['events_per_s']:,} events/s",
                  file=sys.stderr)
    short, long_ = res["10 min"], res[f"{a.hours:g} h"]
    res["summary"] = (f"`roadprofile-estimator --replay` of {a.hours:g} h of data ({long_['log_bytes'] / 1e9:.1f} GB log, "
                      f"{long_['events']:,} events): resident **{long_['resident_at_end_kb']} kB** at the end, peak "
                      f"{long_['peak_resident_kb']} kB; for 10 minutes of the same data {short['resident_at_end_kb']} kB "
                      f"at the end, peak {short['peak_resident_kb']} kB; {long_['events_per_s']:,} "
                      f"events/s (10 minutes: {short['events_per_s']:,})")
    print(res["summary"])
    return res


if __name__ == "__main__":
    main()
