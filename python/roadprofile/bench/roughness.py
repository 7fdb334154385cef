"""Roughness end to end: the IRI and the ISO 8608 class from the estimator's profile against those
of the road it drove.

For each ISO 8608 road (classes B, C, D; 650 m) at 20, 50 and 80 km/h: the plant drives it, the
estimator replays the sensors (the default mode, and the paper's method for comparison), and
`roadprofile roughness`'s analysis runs on the output. Per 100 m segment, the IRI of the lasers'
fused track (and of the raw laser, and of the paper's method) against the IRI of the true road
under laser 1: the median and the worst relative error over the segments. At 50 km/h, the ISO
8608 class and Gd(n0) of the fused track (over the band it states) against the road's own class
and its synthesis' Gd(n0).

Targets (issue #24): IRI within 2 % (median) and 5 % (worst); the class right and Gd(n0) within
25 % for B, C and D at 50 km/h.

    python -m roadprofile.bench.roughness [--seeds 1] [--out bench/results/roughness.md]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from roadprofile.bench import as_typed
from roadprofile.lcm_util import binary, lcm_env, repo_root

ROADS = ("B", "C", "D")
SPEEDS_KPH = (20, 50, 80)
LENGTH_M = 650.0


def _sim(tmp: Path, road: str, kph: float, seed: int) -> Path:
    log = tmp / f"{road}_{kph:g}_{seed}.lcmlog"
    subprocess.run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "-o", str(log), "--road", f"iso-{road}",
                    "--road-length-m", str(LENGTH_M), "--speed-kph", str(kph), "--seed", str(seed)], check=True)
    return log


def _replay(log: Path, mode: str) -> Path:
    out = log.with_name(f"{log.stem}_{mode}.lcmlog")
    subprocess.run([str(binary("roadprofile-estimator")), "--quiet", "--mode", mode, "--replay", str(log), "-o", str(out)],
                   check=True, env=lcm_env())
    return out


def _raw_track(log):
    """The raw laser 1 signal as a profile (no body motion removed), as the roughness tool sees a track."""
    p = log.profile[sorted(log.ids)[0]]
    v = np.asarray(p["valid"], bool)
    x, h = np.asarray(p["distance_m"], float)[v], np.asarray(p["raw_height_m"], float)[v]
    o = np.argsort(x, kind="stable")
    return x[o], h[o] - np.mean(h), None


def _errors(est: list, true: list) -> list[float]:
    out = []
    for e, t in zip(est, true):
        if e["iri_m_per_km"] is not None and t["iri_m_per_km"] is not None and e["start_m"] >= 100.0:
            out.append(abs(e["iri_m_per_km"] - t["iri_m_per_km"]) / t["iri_m_per_km"])
    return out


def run_cell(tmp: Path, road: str, kph: float, seed: int) -> dict:
    from roadprofile.logstream import stream_log
    from roadprofile.roughness import analyse_tracks, log_tracks
    log = _sim(tmp, road, kph, seed)
    cell = dict(road=road, speed_kph=kph, seed=seed)
    for mode in ("default", "paper"):
        est = _replay(log, "paper" if mode == "paper" else _default_mode())
        arrays = stream_log(str(est))
        tracks = log_tracks(arrays)
        truth_name = next(n for n in tracks if n.startswith("true road"))
        if mode == "default":
            tracks["raw laser 1"] = _raw_track(arrays)
        result = analyse_tracks(str(est), tracks, 100.0, 0.05)["tracks"]
        true = result[truth_name]["segments"]
        cell["true_iri_m_per_km"] = float(np.mean([s["iri_m_per_km"] for s in true if s["iri_m_per_km"] is not None]))
        names = {"default": {"fused": "fused", "raw": "raw laser 1"}, "paper": {"paper": "fused"}}[mode]
        for key, name in names.items():
            err = _errors(result[name]["segments"], true)
            cell[key] = dict(median=float(np.median(err)) if err else None, worst=float(np.max(err)) if err else None,
                             segments=len(err))
        if mode == "default":
            cell["iso8608"] = result["fused"]["iso8608"]
            cell["true_iso8608"] = result[truth_name]["iso8608"]
        est.unlink()
    log.unlink()
    return cell


def _default_mode() -> str:
    from roadprofile.config import Config
    return str(Config().estimator["mode"])


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def table(cells: list[dict], mode: str) -> str:
    from roadprofile.sim.roads import ISO8608_GD_N0_M3
    lines = [f"IRI per 100 m segment against the true road's (relative error, median (worst) over the segments "
             f"after the first; {LENGTH_M:g} m roads; estimator mode {mode}):", "",
             "| road | km/h | seed | true IRI m/km | roadprofile (fused) | paper's method | raw laser |", "|---|---|---|---|---|---|---|"]
    for c in sorted(cells, key=lambda c: (c["road"], c["speed_kph"], c["seed"])):
        ok = c["fused"]["median"] is not None and c["fused"]["median"] <= 0.02 and c["fused"]["worst"] <= 0.05
        lines.append(f"| ISO {c['road']} | {c['speed_kph']:g} | {c['seed']} | {c['true_iri_m_per_km']:.2f} | "
                     f"{_pct(c['fused']['median'])} ({_pct(c['fused']['worst'])}) {'✓' if ok else '✗'} | "
                     f"{_pct(c['paper']['median'])} ({_pct(c['paper']['worst'])}) | "
                     f"{_pct(c['raw']['median'])} ({_pct(c['raw']['worst'])}) |")
    lines += ["", "ISO 8608 at 50 km/h, the fused track over the band it states, against the road's synthesis:", "",
              "| road | seed | class | Gd(n0) e-6 m³ | road's Gd(n0) | error | free-fit w | band m |",
              "|---|---|---|---|---|---|---|---|"]
    for c in sorted(cells, key=lambda c: (c["road"], c["seed"])):
        if c["speed_kph"] != 50 or not c["iso8608"]:
            continue
        iso, gd0 = c["iso8608"], ISO8608_GD_N0_M3[c["road"]]
        err = iso["gd_n0_m3"] / gd0 - 1
        ok = iso["class"] == c["road"] and abs(err) <= 0.25
        lines.append(f"| ISO {c['road']} | {c['seed']} | {iso['class']} {'✓' if ok else '✗'} | {iso['gd_n0_m3'] * 1e6:.1f} | "
                     f"{gd0 * 1e6:.1f} | {100 * err:+.1f} % | {iso['free_waviness']:.2f} | "
                     f"{iso['band_m'][0]:.2f}-{iso['band_m'][1]:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=1, help="seeds per road and speed (default 1)")
    p.add_argument("--first-seed", type=int, default=100, help="the first seed (default 100)")
    p.add_argument("--out", help="also write the table here (markdown) and its data next to it (.json)")
    a = p.parse_args(argv)
    from tqdm import tqdm
    mode = _default_mode()
    # Each road class its own seed (its own road), driven at every speed.
    jobs = [(r, v, a.first_seed + k * len(ROADS) + i) for k in range(a.seeds) for i, r in enumerate(ROADS)
            for v in SPEEDS_KPH]
    cells = []
    with tempfile.TemporaryDirectory() as tmp:
        for r, v, s in tqdm(jobs, desc="roughness", unit="drive", disable=not sys.stderr.isatty()):
            cells.append(run_cell(Path(tmp), r, v, s))
    text = table(cells, mode)
    print(text)
    if a.out:
        out = Path(a.out)
        from roadprofile.outputs import write_output
        write_output(out, "## Roughness\n\n" + text + "\n\nReproduce: `python -m roadprofile.bench.roughness "
                     f"--seeds {a.seeds} --out {as_typed(a.out)}`\n")
        write_output(out.with_suffix(".json"), json.dumps(cells, indent=1) + "\n")
    return {"cells": cells, "table": text}


if __name__ == "__main__":
    main()
