"""How fast the simulated plant writes a log: 10 minutes of driving (all channels) on an ISO 8608
class C road at 60 km/h, on one core. Prints the speed-up over real time.

    python -m roadprofile.bench.plant_speed [--minutes 10]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=10.0)
    a = p.parse_args(argv)
    seconds = a.minutes * 60
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "plant.lcmlog")
        cmd = [sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", log, "--road", "iso-C",
               "--road-length-m", str(seconds * 60 / 3.6 + 50), "--speed-kph", "60", "--duration-s", str(seconds)]
        # One core: pin the process (and its BLAS threads) to CPU 0.
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        t0 = time.perf_counter()
        subprocess.run(["taskset", "-c", "0", *cmd], check=True, env=env)
        wall = time.perf_counter() - t0
        size = os.path.getsize(log)
    out = dict(simulated_s=seconds, wall_s=wall, speedup=seconds / wall, log_mb=size / 1e6)
    print(f"plant: {seconds:.0f} s of driving (ISO C, 60 km/h, all channels) written to a "
          f"{out['log_mb']:.0f} MB log in {wall:.1f} s on one core = {out['speedup']:.0f}x real time "
          f"(target >= 60x)")
    return out


if __name__ == "__main__":
    main()
