"""Copy the figures of the last benchmark run (bench/results/results.md) into the README and
docs/accuracy.md.

Each generated block is marked with HTML comments, <!-- bench:NAME --> ... <!-- /bench:NAME -->
(invisible when rendered): `run` (commit and date), `accuracy` (the table and its legend),
`speed` (the speed and resource bullets), `calibration` (the Monte Carlo table and lines),
`positions` (the position references' table, when the results have it), `summary` (the
README's short table, made from the accuracy table), and from bench/results/roughness.md and
.json (python -m roadprofile.bench.roughness) `roughness` (its tables) and `roughness_summary`
(the README's line). Only those blocks change; the prose around
them is the documents' own.

    python -m roadprofile.bench.readme [--check]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from roadprofile.lcm_util import repo_root

BLOCKS = ("run", "accuracy", "speed", "calibration", "positions", "summary", "roughness", "roughness_summary")
# Which blocks each document carries.
DOCUMENTS = {"README.md": ("run", "summary", "roughness_summary"),
             "docs/accuracy.md": ("run", "accuracy", "speed", "calibration", "positions", "roughness")}


def roughness_blocks(md: str, cells: list[dict]) -> dict:
    """The roughness tables (roughness.md without its title) and the README's line about them."""
    body = md.split("\n", 1)[1].strip() if md.startswith("## Roughness") else md.strip()
    fused = [c["fused"] for c in cells if c["fused"]["median"] is not None]
    paper = [c["paper"] for c in cells if c["paper"]["median"] is not None]
    iso = [c for c in cells if c["speed_kph"] == 50 and c["iso8608"]]
    right = sum(c["iso8608"]["class"] == c["road"] for c in iso)
    roads = "/".join(sorted({c["road"] for c in cells}))
    kph = "/".join(f"{v:g}" for v in sorted({c["speed_kph"] for c in cells}))
    line = (f"IRI per 100 m within {100 * max(f['median'] for f in fused):.1f} % (median) and "
            f"{100 * max(f['worst'] for f in fused):.1f} % (worst) of the true road's on ISO {roads} roads at "
            f"{kph} km/h (the paper's method: {100 * min(p['median'] for p in paper):.0f}-"
            f"{100 * max(p['median'] for p in paper):.0f} %); the ISO 8608 class right on {right} of {len(iso)} "
            "roads at 50 km/h")
    return {"roughness": body, "roughness_summary": line}


def _median(cell: str) -> str:
    """'0.13 (0.16) ✓' -> '0.13'."""
    return cell.split()[0] if cell.strip() and cell.strip() != "-" else "-"


def _config_default_mode() -> str:
    from roadprofile.config import Config
    return str(Config().estimator["mode"])


def summary_from_accuracy(accuracy: str, default_mode: str | None = None) -> str:
    """The README's table: per scenario, the height RMS of the raw signal, the paper's method and
    the default mode (the config's estimator.mode; other modes' rows are left to
    docs/accuracy.md), and the position drift of the default mode causal and offline."""
    rows: dict[str, dict[str, list[str]]] = {}
    header = None
    for line in accuracy.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 6 or set(line.replace("|", "").strip()) <= set("-: "):
            continue
        if cells[0] == "scenario":
            header = cells
            continue
        if header:
            rows.setdefault(cells[0], {})[cells[1]] = cells
    if not header:
        raise ValueError("the accuracy section has no table with a 'scenario' header")
    rms, pos = header.index("RMS mm"), header.index("position drift / 10 m cm")
    modes = {m for r in rows.values() for m in r}
    default = default_mode if default_mode is not None else _config_default_mode()
    if default not in modes:
        raise ValueError(f"the accuracy table has no rows of the default mode ({default})")
    out = [f"| scenario | raw mm | paper mm | roadprofile mm | position cm per 10 m | offline position |",
           "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        get = lambda mode, col: _median(r[mode][col]) if mode in r else "-"  # noqa: E731
        out.append(f"| {name} | {get('raw', rms)} | {get('paper', rms)} | **{get(default, rms)}** | "
                   f"{get(default, pos)} | {get('offline', pos)} |")
    return "\n".join(out)


def blocks_from_results(results_md: str) -> dict:
    """The generated blocks' texts, from a results.md written by run_all."""
    m = re.search(r"on (\S+), commit (\w+(?:-dirty)?)", results_md)
    if not m:
        raise ValueError("results.md has no 'on DATE, commit SHA' line: not written by run_all?")

    def section(title: str, next_title: str | None) -> str:
        head = f"## {title}\n"
        if head not in results_md:
            raise ValueError(f"results.md has no '{title}' section")
        body = results_md.split(head, 1)[1]
        if next_title:
            body = body.split(f"## {next_title}\n", 1)[0]
        # A section ends at the next one, whichever it is (run_all may add sections between).
        body = ("\n" + body).split("\n## ", 1)[0]
        return body.strip()

    positions = "## Position references\n" in results_md
    blocks = {"run": f"commit {m.group(2)}, {m.group(1)}",
              "accuracy": section("Estimator accuracy", "Position references" if positions else None),
              "speed": section("Speed", "Calibration"),
              "calibration": section("Calibration", "Estimator accuracy")}
    if positions:
        blocks["positions"] = section("Position references", None)
    blocks["summary"] = summary_from_accuracy(blocks["accuracy"])
    return blocks


def splice(readme: str, blocks: dict, names=None) -> str:
    """The document with each marked block's content replaced (inline markers stay inline);
    `names`: only these blocks (default: all of `blocks`)."""
    for name, text in blocks.items():
        if names is not None and name not in names:
            continue
        pattern = re.compile(rf"(<!-- bench:{name} -->)(.*?)(<!-- /bench:{name} -->)", re.S)
        found = pattern.search(readme)
        if not found:
            raise ValueError(f"the document has no <!-- bench:{name} --> ... <!-- /bench:{name} --> block")
        inline = "\n" not in found.group(2)
        body = text if inline else f"\n{text}\n"
        readme = readme[:found.start(2)] + body + readme[found.end(2):]
    return readme


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="only say whether the README is up to date (exit 1 if not)")
    a = p.parse_args(argv)
    root = repo_root()
    results_path = root / "bench" / "results" / "results.md"
    if not results_path.is_file():
        print(f"{results_path}: not found; run ./tools/bench first", file=sys.stderr)
        return 2
    blocks = blocks_from_results(results_path.read_text())
    rough = root / "bench" / "results" / "roughness.md"
    if rough.is_file():
        import json
        blocks.update(roughness_blocks(rough.read_text(), json.loads(rough.with_suffix(".json").read_text())))
    stale = []
    for rel, names in DOCUMENTS.items():
        path = root / rel
        new = splice(path.read_text(), blocks, [n for n in names if n in blocks])
        if new != path.read_text():
            stale.append(rel)
            if not a.check:
                Path(path).write_text(new)
    if a.check:
        print("README and docs/accuracy.md figures match bench/results/results.md" if not stale else
              f"{', '.join(stale)}: figures differ from bench/results/results.md: run python -m roadprofile.bench.readme")
        return 1 if stale else 0
    print(f"{', '.join(DOCUMENTS)}: figures from {results_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
