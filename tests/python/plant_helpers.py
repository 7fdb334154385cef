"""Builds plants for tests from the same options the CLI takes."""

import argparse

import numpy as np

from roadprofile.sim.scenario import add_scenario_arguments


def imu_pitched_plant_config(root, tmp_path, deg: float):
    """A copy of the default config whose plant IMU is pitched `deg` on its mount (the estimator
    keys unchanged)."""
    text = (root / "config" / "paper_halfcar.yaml").read_text()
    assert "imu_pitch_misalignment_deg: 0.0 " in text
    path = tmp_path / f"plant_imu_pitch{deg}.yaml"
    path.write_text(text.replace("imu_pitch_misalignment_deg: 0.0 ", f"imu_pitch_misalignment_deg: {deg} "))
    return path


def plant_args(*argv):
    p = argparse.ArgumentParser()
    p.add_argument("--config")
    p.add_argument("--ideal", action="store_true")
    p.add_argument("--grade-load-transfer", action="store_true")
    add_scenario_arguments(p)
    return p.parse_args(list(argv))


def make_plant(*argv, config=None, substep_s=None):
    from roadprofile.config import Config
    from roadprofile.sim_cli import build_plant
    cfg = config or Config()
    if substep_s is not None:
        import dataclasses
        cfg.simulation = dataclasses.replace(cfg.simulation, substep_s=substep_s)
    return build_plant(plant_args(*argv), cfg)


def run_all(plant, duration_s):
    """Concatenated chunks of a whole run."""
    n = int(round(duration_s * plant.rate_hz))
    chunks = []
    while n > 0:
        k = min(n, 400)
        chunks.append(plant.next_chunk(k))
        n -= k
    out = {}
    for key in chunks[0]:
        if key == "lasers":
            out[key] = [{f: np.concatenate([c["lasers"][i][f] for c in chunks]) for f in chunks[0]["lasers"][i]}
                        for i in range(len(chunks[0]["lasers"]))]
        else:
            out[key] = np.concatenate([c[key] for c in chunks])
    return out
