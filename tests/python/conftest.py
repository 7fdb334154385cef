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
            subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--log", str(path), *args],
                           check=True)
            cache[name] = path
        return cache[name]
    return make


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt
    plt.close("all")
