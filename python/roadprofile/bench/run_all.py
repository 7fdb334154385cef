"""Runs every benchmark and writes bench/results/results.md and results.json with the machine,
the commit and the date. Used by ./tools/bench.

    python -m roadprofile.bench.run_all [--seeds 10] [--quick]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
from pathlib import Path

from roadprofile.lcm_util import repo_root


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return dict(cpu=cpu, cores=os.cpu_count(), python=platform.python_version(), load_1min_at_start=load)


def commit() -> str:
    try:
        sha = subprocess.run(["git", "-C", str(repo_root()), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        # The previous run's results are not part of what is measured.
        dirty = subprocess.run(["git", "-C", str(repo_root()), "status", "--porcelain", "--untracked-files=no", "--",
                                ".", ":(exclude)bench/results"], capture_output=True, text=True).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=10, help="seeds per accuracy scenario (default 10)")
    p.add_argument("--quick", action="store_true", help="2 seeds and 2-minute speed runs")
    a = p.parse_args(argv)
    from roadprofile.bench import (accuracy, calibration, latency, network_latency, plant_speed, plot_memory,
                                   position_reference, replay_soak, replay_speed, roughness)
    from roadprofile.lcm_util import binary
    seeds = 2 if a.quick else a.seeds
    minutes = "2" if a.quick else "10"
    info = dict(date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"), commit=commit(),
                machine=machine())
    print("== plant speed ==")
    plant = plant_speed.main(["--minutes", minutes])
    print("== replay throughput ==")
    replay = replay_speed.main(["--minutes", minutes])
    print("== live latency and CPU ==")
    live = latency.main(["--seconds", "10", "--repeats", "1"] if a.quick else ["--seconds", "20", "--repeats", "4"])
    print("== soak (memory, time per message, bounded outputs) ==")
    soak = subprocess.run([binary("rp-soak"), "--hours", "1" if a.quick else "24"], capture_output=True, text=True)
    print(soak.stdout)
    print("== replay soak (the real binary over a 24 h log against 10 minutes) ==")
    long_replay = replay_soak.main(["--hours", "1" if a.quick else "24"])
    print("== calibration Monte Carlo ==")
    cal = calibration.main(["--runs", "5" if a.quick else "50"])
    print("== estimator accuracy ==")
    table = accuracy.main(["--seeds", str(seeds)])
    print("== sensor-network latency ==")
    network = network_latency.main(["--seeds", str(min(seeds, 5))])
    print("== position references ==")
    positions = position_reference.main(["--seeds", str(seeds)])
    out = repo_root() / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    print("== plot memory ==")
    plot_mem = plot_memory.main(["--minutes", "10" if a.quick else "60"])
    print("== roughness ==")
    roughness.main(["--out", str(out / "roughness.md")])
    soak_line = [l for l in soak.stdout.splitlines() if l.startswith("soak") or l.startswith("  heave")]
    (out / "results.json").write_text(json.dumps(dict(info, plant=plant, replay=replay, live=live, soak=soak.stdout,
                                                      replay_soak=long_replay,
                                                      calibration=cal, accuracy=table, network_latency=network["summary"],
                                                      positions=positions, plot_memory=plot_mem), indent=1))
    m = info["machine"]
    md = [f"# Benchmark results\n",
          f"Made by `./tools/bench` on {info['date']}, commit {info['commit']}, {m['cpu']} ({m['cores']} cores, "
          f"load {m['load_1min_at_start']:.2f} at start).\n",
          "## Speed\n",
          f"- plant: {plant['simulated_s']:.0f} s of driving written to a log in {plant['wall_s']:.1f} s on one core: "
          f"**{plant['speedup']:.0f}x real time** (target >= 60x)",
          f"- replay: {replay['messages']} messages, {replay['runs']} runs on one core: median "
          f"**{replay['median_msgs_per_s']:,.0f} msg/s** (min {replay['min_msgs_per_s']:,.0f}, max "
          f"{replay['max_msgs_per_s']:,.0f}); target >= 500,000",
          f"- live on loopback, laser message to its ROAD_PROFILE ({live['samples']} samples): median "
          f"{live['median_us']:.0f} us, **p99 {live['p99_us']:.0f} us**, max {live['max_us']:.0f} us (target p99 < 1 ms); "
          f"estimator CPU **{live['cpu_percent_of_one_core']:.2f} % of one core** (target < 2 %; median of {live['runs']} runs, "
          f"{live['cpu_min']:.2f}-{live['cpu_max']:.2f}; both threads on the start core); not pinned at all (`--cpu any`): "
          f"p99 {live['unpinned']['p99_us']:.0f} us, CPU {live['unpinned']['cpu_percent_of_one_core']:.2f} %; "
          f"without the kernel channel filter "
          f"(`--no-socket-filter`): CPU {live['no_filter']['cpu_percent_of_one_core']:.2f} %, "
          f"{live['no_filter']['wakeups_per_s']:.0f} thread wake-ups/s against {live['wakeups_per_s']:.0f}. "
          f"Against the floor in the same run (`rp-bus-floor`, the same LCM I/O without estimation: p99 "
          f"{live['floor']['p99_us']:.0f} us, CPU {live['floor']['cpu_percent_of_one_core']:.2f} %): p99 "
          f"{live['p99_ratio_to_floor']:.2f}x, CPU {live['cpu_ratio_to_floor']:.2f}x. "
          "Sensor channels at the paper's rates; the measuring process shares the cores",
          "- soak (`build/bin/rp-soak`): " + " ".join(l.strip() for l in soak_line),
          "- replay soak (`python -m roadprofile.bench.replay_soak`): "
          + long_replay.get("summary", long_replay.get("skipped", "")),
          f"- `roadprofile plot` of {plot_mem['minutes']:g} min of log ({plot_mem['log_mb']:.0f} MB, "
          f"`python -m roadprofile.bench.plot_memory`): peak **{plot_mem['plot_peak_mb']:.0f} MB** resident "
          f"(target < 500 MB for an hour), {plot_mem['plot_s']:.0f} s; a bare read of the same log: "
          f"{plot_mem['floor_peak_mb']:.0f} MB, {plot_mem['floor_s']:.0f} s\n",
          "## Calibration\n", calibration.format_result(cal) + "\n",
          "## Estimator accuracy\n", accuracy.format_table(table, seeds) + "\n",
          "## Sensor-network latency\n", network["markdown"] + "\n",
          "## Position references\n", position_reference.format_table(positions, seeds)]
    (out / "results.md").write_text("\n".join(md) + "\n")
    print(f"\nwrote {out / 'results.md'} and {out / 'results.json'}")
    if a.quick:
        print("README not updated (a --quick run); python -m roadprofile.bench.readme would copy these figures")
    else:
        from roadprofile.bench import readme
        readme.main([])


if __name__ == "__main__":
    main()
