"""Reading the YAML config from Python with the C++ loader (one parser, one set of key checks)."""

from __future__ import annotations

from pathlib import Path

from roadprofile import _core
from roadprofile.sim.sim_params import SimParams

# A config that cannot be used: str() names the file and the key.
ConfigError = _core.ConfigError


def default_config_path() -> str:
    """config/paper_halfcar.yaml of this checkout, or <prefix>/share/roadprofile/config/ installed."""
    from roadprofile.lcm_util import installed_prefix
    prefix = installed_prefix()
    if prefix is not None:
        return str(prefix / "share" / "roadprofile" / "config" / "paper_halfcar.yaml")
    return str(Path(__file__).resolve().parents[2] / "config" / "paper_halfcar.yaml")


class Config:
    """The validated config as dicts: .vehicle, .lasers, .sensors, .estimator, .simulation."""

    def __init__(self, path: str | None = None):
        self.path = path or default_config_path()
        _core.validate_config(self.path)  # raises ConfigError naming key and file
        raw = _core.read_yaml(self.path)
        self.raw = raw
        self.vehicle = raw["vehicle"]
        self.lasers = raw["lasers"]
        self.sensors = raw["sensors"]
        self.estimator = raw["estimator"]
        if "simulation" not in raw:
            raise ValueError(f"{self.path}: config key 'simulation' is missing (needed by the simulator)")
        self.simulation = SimParams.from_dict(raw["simulation"], self.path)
