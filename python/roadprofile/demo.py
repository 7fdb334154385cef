"""`roadprofile demo` (run by ./tools/demo): the whole chain live on LCM.

The simulated plant and the estimator run as separate processes on a bus of their own (udpm on
loopback, ttl=0, a random port: nothing else on the machine hears them or is heard), lcm-logger
records everything, and afterwards the log is plotted and scored against the plant's truth.
Every child runs in its own process group and is stopped on exit, Ctrl-C or failure.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from roadprofile.cli_common import HelpFormatter, add_moved, add_version
from roadprofile.lcm_util import binary, installed_prefix, isolated_url, lcm_env, real_lcm_binary, repo_root


def default_output() -> str:
    # Installed, the prefix is not the user's to write into.
    return "roadprofile-demo" if installed_prefix() is not None else str(repo_root() / "out" / "demo")


def add_parser(sub):
    p = sub.add_parser("demo", help="plant + estimator live on LCM, a log, plots and the accuracy summary",
                       description=__doc__, formatter_class=HelpFormatter)
    add_version(p, "roadprofile demo")
    p.add_argument("-o", "--output", default=default_output(), metavar="FOLDER",
                   help="output folder (default: out/demo of the checkout; installed: ./roadprofile-demo)")
    add_moved(p, "--out", "-o/--output")
    p.add_argument("--speed-kph", type=float, default=30.0, help="speed over the paper's bump (default 30)")
    p.add_argument("--speed", type=float, default=1.0, help="times faster than real time (default 1)")
    add_moved(p, "--rate", "--speed")
    p.add_argument("--seed", type=int, default=1, help="random seed of the drive (default 1)")
    p.set_defaults(run=run)
    return p


class Supervisor:
    def __init__(self):
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def start(self, name, cmd, **kw):
        print(f"[demo] starting {name}: {' '.join(cmd)}", file=sys.stderr)
        p = subprocess.Popen(cmd, start_new_session=True, env=lcm_env(), **kw)
        self.procs.append((name, p))
        return p

    def stop(self, name, p, sig=signal.SIGINT, timeout=5.0):
        if p.poll() is not None:
            return p.returncode
        try:
            os.killpg(p.pid, sig)
            return p.wait(timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            return p.wait()

    def stop_all(self):
        for name, p in reversed(self.procs):
            self.stop(name, p)


def run(args) -> int:
    from roadprofile.outputs import OutputError, output_folder, write_output
    try:
        out = output_folder(args.output)
    except OutputError as exc:
        print(f"[demo] error: {exc}", file=sys.stderr)
        return 1
    log = out / "demo.lcmlog"
    url = isolated_url()
    sup = Supervisor()
    bump_at = 30.0
    try:
        logger = sup.start("lcm-logger", [real_lcm_binary("lcm-logger"), "-q", "-f", f"--lcm-url={url}", str(log)])
        est = sup.start("estimator", [binary("roadprofile-estimator"), "--lcm-url", url])
        time.sleep(0.5)
        for name, p in (("lcm-logger", logger), ("estimator", est)):
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited at start (code {p.returncode})")
        plant = sup.start("plant", [sys.executable, "-m", "roadprofile.cli", "sim", "--lcm-url", url, "--road", "bump",
                                    "--bump-at-m", str(bump_at), "--speed-kph", str(args.speed_kph),
                                    "--speed", str(args.speed), "--seed", str(args.seed)])
        if plant.wait() != 0:
            raise RuntimeError(f"the plant failed (code {plant.returncode})")
        time.sleep(0.5)  # let the last messages through
        sup.stop("estimator", est)
        sup.stop("lcm-logger", logger)
        print(f"[demo] recorded {log} ({log.stat().st_size / 1e6:.1f} MB)", file=sys.stderr)
    except KeyboardInterrupt:
        print("[demo] interrupted: stopping everything", file=sys.stderr)
        return 130
    except (RuntimeError, OSError) as exc:
        print(f"[demo] error: {exc}", file=sys.stderr)
        return 1
    finally:
        sup.stop_all()

    from roadprofile.logstream import stream_log
    from roadprofile.plots import make_figures
    from roadprofile.scoring import format_scores, score_arrays
    arrays = stream_log(str(log))
    figures = make_figures(arrays, str(out / "plots"))
    scores = score_arrays(arrays, bump=(bump_at, bump_at + 0.35))
    summary = format_scores(scores)
    write_output(out / "accuracy.txt", summary + "\n")
    print("\nAccuracy against the plant's truth (errors high-passed at 20 m):")
    print(summary)
    print(f"\nlog:      {log}\nplots:    {out / 'plots'} ({len(figures)} figures)\nsummary:  {out / 'accuracy.txt'}")
    return 0
