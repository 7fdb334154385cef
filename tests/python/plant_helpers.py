"""Builds plants for tests from the same options the CLI takes."""

import argparse

import numpy as np

from roadprofile.sim.scenario import add_scenario_arguments


def plant_args(*argv):
    p = argparse.ArgumentParser()
    p.add_argument("--config")
    p.add_argument("--ideal", action="store_true")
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
