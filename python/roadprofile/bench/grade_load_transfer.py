"""What a grade's load transfer, which the textbook half-car leaves out, does to each mode.

On a grade the weight has a component along the road at the CG, which the tyres hold at the road:
the car's load moves from the front tyres to the rear by M g h_cg sin(grade) / wheelbase, and a
climb squats the car as accelerating does (some 4 mrad on a 6 % grade with Table 1's car). The
plant has it with `roadprofile sim --grade-load-transfer`; the estimator's model does not
(docs/kalman.md, open work 5, says why). Each row is run on the bench's plant and on the same
plant with the load transfer, the estimator unchanged.

    python -m roadprofile.bench.grade_load_transfer [--seeds 5] [--out bench/results/grade_load_transfer.md]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from roadprofile.bench import accuracy, as_typed

ROWS = ("hill 2 m over 100 m, 30 km/h", "long hill 20 m over 1500 m, 30 km/h", "bump 30 km/h",
        "braking 3 m/s^2 from 40 km/h")
SUFFIX = ", grade load transfer"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=5, help="seeds per row (default 5)")
    p.add_argument("--modes", default="complementary,kalman", help="estimator modes (default complementary,kalman)")
    p.add_argument("--out", help="write the table here (markdown)")
    a = p.parse_args(argv)
    accuracy.select_modes(p, a.modes)
    results = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        for name in ROWS:
            args, bump, targets, plant, both, plant_values = accuracy.scenario_parts(name)
            loaded = args + ["--grade-load-transfer"]
            accuracy.SCENARIOS[name + SUFFIX] = (loaded, bump, targets)  # for format_table's targets
            for row, row_args in ((name, args), (name + SUFFIX, loaded)):
                results[row] = [accuracy.run_case(Path(tmp), row, row_args, seed, bump, None, plant, both, plant_values)
                                for seed in range(1, a.seeds + 1)]
                print(f"  {row}: done ({time.monotonic() - t0:.0f} s)", file=sys.stderr)
    table = accuracy.summarise(results)
    text = accuracy.format_table(table, a.seeds)
    print(text)
    if a.out:
        from roadprofile.outputs import write_output
        write_output(Path(a.out), "## A grade's load transfer\n\n" + text + "\n\nReproduce: "
                     f"`python -m roadprofile.bench.grade_load_transfer --seeds {a.seeds} --out {as_typed(a.out)}`\n")
    return table


if __name__ == "__main__":
    main()
