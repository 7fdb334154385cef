"""Benchmarks: separate from the tests, each a `python -m roadprofile.bench.NAME` command."""

import os


def as_typed(path) -> str:
    """A path as a reader would type it in a reproduce line: relative to where the command runs
    (the repository, for ./tools/bench) when it is inside it, not this machine's absolute path."""
    rel = os.path.relpath(path)
    return str(path) if rel.startswith("..") else rel
