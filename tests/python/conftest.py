import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("RP_BUILD", ROOT / "build"))


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def bin_dir():
    return BUILD / "bin"


@pytest.fixture
def bus_url():
    """A udpm URL on loopback with ttl=0 and a port of its own for this test."""
    from roadprofile.lcm_util import isolated_url
    return isolated_url()


@pytest.fixture(scope="session")
def sim_log(tmp_path_factory):
    """Make simulated logs once per session: sim_log(name, *args) -> path."""
    cache = {}
    base = tmp_path_factory.mktemp("logs")

    def make(name, *args):
        if name not in cache:
            path = base / f"{name}.lcmlog"
            subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", str(path), *args],
                           check=True)
            cache[name] = path
        return cache[name]
    return make


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt
    plt.close("all")


class LiveProcesses:
    """Children in process groups of their own, stopped with SIGINT (as Ctrl-C would) on exit.

    `lcm-logger` is the real binary from the wheel: its Python wrapper on PATH would leave the
    logger running when signalled.
    """

    def __init__(self):
        self.procs = []

    def start(self, cmd, lcm=True):
        from roadprofile.lcm_util import lcm_env
        p = subprocess.Popen([str(c) for c in cmd], start_new_session=True, env=lcm_env() if lcm else None)
        self.procs.append(p)
        return p

    def estimator(self, bus_url):
        # RP_TEST_MODE=kalman runs the live tests against another estimator mode (by hand).
        mode = ["--mode", os.environ["RP_TEST_MODE"]] if os.environ.get("RP_TEST_MODE") else []
        return self.start([BUILD / "bin" / "roadprofile-estimator", "--quiet", "--lcm-url", bus_url, *mode])

    def logger(self, bus_url, path):
        from roadprofile.lcm_util import real_lcm_binary
        return self.start([real_lcm_binary("lcm-logger"), "-q", "-f", f"--lcm-url={bus_url}", path])

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        import os
        import signal
        for p in reversed(self.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
            p.wait(10)
        return False
