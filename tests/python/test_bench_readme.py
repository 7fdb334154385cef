"""The README's benchmark figures are copied from bench/results/results.md, never typed."""

import pytest

from roadprofile.bench.readme import blocks_from_results, main, splice

RESULTS = """# Benchmark results

Made by `./tools/bench` on 2030-01-02T03:04:05+00:00, commit abc1234, Some CPU (2 cores, load 0.10 at start).

## Speed

- plant: **99x real time**

## Calibration

| a | b |
|---|---|

## Estimator accuracy

| scenario | mode | RMS mm | after-bump RMS mm | bump height err mm | position drift / 10 m cm | preview RMS mm |
|---|---|---|---|---|---|---|
| bump | raw | 2.29 (2.30) | 6.18 (6.20) | - | - | - |
| bump | complementary | 0.11 (0.16) ✓ | 0.13 (0.17) ✓ | 0.19 (0.64) ✓ | 3.23 (7.68) ✓ | 0.13 (0.18) |
"""

ROW = "| bump | complementary | 0.11 (0.16) ✓ |"

README = """# Title

From the bench (<!-- bench:run -->commit old, 1999<!-- /bench:run -->; details).
Prose that stays.

<!-- bench:accuracy -->
| scenario | RMS |
| bump | 9.99 |
<!-- /bench:accuracy -->

Between.

<!-- bench:speed -->
- plant: 1x
<!-- /bench:speed -->

<!-- bench:calibration -->
old table
<!-- /bench:calibration -->

<!-- bench:summary -->
<!-- /bench:summary -->
"""


def test_every_marked_block_takes_the_results_and_the_prose_stays():
    out = splice(README, blocks_from_results(RESULTS))
    assert "(<!-- bench:run -->commit abc1234, 2030-01-02T03:04:05+00:00<!-- /bench:run -->; details)" in out
    assert ROW in out and "9.99" not in out
    assert "- plant: **99x real time**" in out and "1x\n" not in out
    assert "| a | b |" in out and "old table" not in out
    for prose in ("# Title", "Prose that stays.", "Between."):
        assert prose in out
    assert splice(out, blocks_from_results(RESULTS)) == out  # idempotent


def test_a_missing_marker_is_named():
    with pytest.raises(ValueError, match="bench:speed"):
        splice(README.replace("<!-- bench:speed -->", ""), blocks_from_results(RESULTS))


def test_the_repos_readme_shows_the_committed_benchmark_figures():
    # A benchmark run whose figures were not copied into the README (or figures typed by hand)
    # fails here: python -m roadprofile.bench.readme copies them.
    assert main(["--check"]) == 0


def test_the_position_references_get_their_own_block_when_the_results_have_them():
    results = RESULTS + "\n## Position references\n\n| scenario | GPS mean |\n| bump | 2.97 |\n"
    blocks = blocks_from_results(results)
    assert "2.97" in blocks["positions"] and "2.97" not in blocks["accuracy"]
    assert ROW in blocks["accuracy"]
    assert "positions" not in blocks_from_results(RESULTS)
    readme = README + "\n<!-- bench:positions -->\nold\n<!-- /bench:positions -->\n"
    assert "| bump | 2.97 |" in splice(readme, blocks)


def test_the_readmes_summary_is_made_from_the_accuracy_table():
    # Per scenario: raw, paper and default-mode heights (medians), the default mode's position.
    summary = blocks_from_results(RESULTS)["summary"]
    assert "| bump | 2.29 | - | **0.11** | 3.23 | - |" in summary.splitlines()
    out = splice("a\n<!-- bench:summary -->\nold\n<!-- /bench:summary -->\nb", blocks_from_results(RESULTS),
                 ["summary"])
    assert "**0.11**" in out and "old" not in out
    with pytest.raises(ValueError, match="scenario"):
        blocks_from_results(RESULTS.replace("| scenario | mode |", "| what | mode |"))


def test_the_readmes_roughness_line_states_the_worst_cells_of_the_roughness_bench():
    from roadprofile.bench.readme import roughness_blocks
    cell = lambda road, kph, med, worst, paper, cls: dict(  # noqa: E731
        road=road, speed_kph=kph, fused=dict(median=med, worst=worst), paper=dict(median=paper, worst=paper),
        iso8608=dict(**{"class": cls}) if kph == 50 else None)
    cells = [cell("B", 20, 0.004, 0.011, 0.49, "B"), cell("B", 50, 0.003, 0.008, 0.24, "B"),
             cell("C", 50, 0.006, 0.031, 0.22, "D")]
    blocks = roughness_blocks("## Roughness\n\n| table |\n", cells)
    assert blocks["roughness"] == "| table |"
    line = blocks["roughness_summary"]
    assert "within 0.6 % (median) and 3.1 % (worst)" in line and "22-49 %" in line and "right on 1 of 2" in line, line


def test_the_readmes_summary_is_the_configs_default_mode_even_with_other_modes_in_the_table():
    # The accuracy table also has mode kalman's rows: the README's column is the default mode's
    # (the config's estimator.mode), whatever other modes the table holds.
    from roadprofile.bench.readme import summary_from_accuracy
    from roadprofile.config import Config
    table = blocks_from_results(RESULTS)["accuracy"] + (
        "\n| bump | kalman | 0.55 (0.60) | 0.13 (0.17) | 0.19 (0.64) | 9.99 (9.99) | 0.13 (0.18) |")
    assert Config().estimator["mode"] == "complementary"
    line = next(ln for ln in summary_from_accuracy(table).splitlines() if ln.startswith("| bump |"))
    assert "**0.11**" in line and "0.55" not in line, line
    line = next(ln for ln in summary_from_accuracy(table, "kalman").splitlines() if ln.startswith("| bump |"))
    assert "**0.55**" in line, line
