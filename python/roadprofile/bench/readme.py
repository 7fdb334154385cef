"""Copy the figures of the last benchmark run (bench/results/results.md) into the README.

The README marks each generated block with HTML comments, <!-- bench:NAME --> ... <!-- /bench:NAME -->
(invisible when rendered): `run` (commit and date), `accuracy` (the table and its legend),
`speed` (the speed and resource bullets), `calibration` (the Monte Carlo table and lines),
`positions` (the position references' table, when the results have it). Only those blocks
change; the prose around them is the README's own.

    python -m roadprofile.bench.readme [--check]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from roadprofile.lcm_util import repo_root

BLOCKS = ("run", "accuracy", "speed", "calibration", "positions")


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
    return blocks


def splice(readme: str, blocks: dict) -> str:
    """The README with each marked block's content replaced (inline markers stay inline)."""
    for name, text in blocks.items():
        pattern = re.compile(rf"(<!-- bench:{name} -->)(.*?)(<!-- /bench:{name} -->)", re.S)
        found = pattern.search(readme)
        if not found:
            raise ValueError(f"README has no <!-- bench:{name} --> ... <!-- /bench:{name} --> block")
        inline = "\n" not in found.group(2)
        body = text if inline else f"\n{text}\n"
        readme = readme[:found.start(2)] + body + readme[found.end(2):]
    return readme


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="only say whether the README is up to date (exit 1 if not)")
    a = p.parse_args(argv)
    root = repo_root()
    readme_path, results_path = root / "README.md", root / "bench" / "results" / "results.md"
    if not results_path.is_file():
        print(f"{results_path}: not found; run ./tools/bench first", file=sys.stderr)
        return 2
    new = splice(readme_path.read_text(), blocks_from_results(results_path.read_text()))
    if a.check:
        same = new == readme_path.read_text()
        print("README figures match bench/results/results.md" if same else
              "README figures differ from bench/results/results.md: run python -m roadprofile.bench.readme")
        return 0 if same else 1
    Path(readme_path).write_text(new)
    print(f"README: figures from {results_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
