"""Issue #22, one command-line language: the same flags mean the same in every tool (-o/--output
for what it writes, --log only for a log it reads, -c/--config, -q/--quiet), every command has
--version with the one version of the project, each default is stated once in --help, and an old
flag name is a one-line error that names the new one."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import pytest

from conftest import ROOT
from roadprofile.lcm_util import lcm_env

PY = ["sim", "plot", "plot-calibration", "spy", "demo", "roughness", "export"]
CPP = ["roadprofile-estimator", "roadprofile-calibrate", "roadprofile-recorder"]
# What each tool writes and reads, by the common flags it must have.
WRITES = {"sim", "plot", "plot-calibration", "demo", "export", "roadprofile-estimator", "roadprofile-calibrate",
          "roadprofile-recorder"}
CONFIG = {"sim", "spy", "roadprofile-estimator", "roadprofile-calibrate"}
QUIET = {"sim", "roughness", "roadprofile-estimator", "roadprofile-calibrate", "roadprofile-recorder"}


def _cmd(bin_dir, tool):
    return [str(bin_dir / tool)] if tool in CPP else [sys.executable, "-m", "roadprofile.cli", tool]


def _run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, env=lcm_env(), timeout=60)


@pytest.fixture(scope="module")
def project_version():
    return tomllib.loads((ROOT / "python" / "pyproject.toml").read_text())["project"]["version"]


@pytest.mark.parametrize("tool", PY + CPP)
def test_every_command_has_the_projects_version(bin_dir, tool, project_version):
    r = _run(_cmd(bin_dir, tool) + ["--version"])
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().endswith(" " + project_version), r.stdout


@pytest.mark.parametrize("tool", PY + CPP)
def test_help_has_the_common_flags_and_states_each_default_once(bin_dir, tool):
    r = _run(_cmd(bin_dir, tool) + ["--help"])
    assert r.returncode == 0, r.stderr
    h = r.stdout
    assert "(default: None)" not in h and "(default: False)" not in h
    # One "(default" per option's help at most (an option's help may span lines).
    for block in re.split(r"\n\s*(?=-)", h):
        assert block.count("(default") <= 1, block
    flags = set(re.findall(r"(?<![\w-])(-{1,2}[a-z][\w-]*)", h))
    if tool in WRITES:
        assert {"-o", "--output"} <= flags, tool
    if tool in CONFIG:
        assert {"-c", "--config"} <= flags, tool
    if tool in QUIET:
        assert {"-q", "--quiet"} <= flags, tool
    # --log is for a log a tool reads: only spy has it.
    assert ("--log" in flags) == (tool == "spy"), tool


@pytest.mark.parametrize("tool,old,new", [
    ("sim", "--log", "-o/--output"), ("sim", "--rate", "--speed"), ("plot", "--out", "-o/--output"),
    ("plot", "--save", "-o/--output"), ("plot", "--seconds", "--window-s"), ("plot-calibration", "--out", "-o/--output"),
    ("demo", "--out", "-o/--output"), ("demo", "--rate", "--speed"),
])
def test_an_old_flag_is_a_one_line_error_naming_the_new_one(bin_dir, tool, old, new):
    r = _run(_cmd(bin_dir, tool) + [old, "x"])
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and old in lines[0] and new in lines[0], r.stderr


@pytest.mark.parametrize("tool", CPP)
def test_a_bad_option_of_a_cpp_command_is_one_line(bin_dir, tool):
    r = _run(_cmd(bin_dir, tool) + ["--no-such-option"])
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--no-such-option" in lines[0], r.stderr


def test_a_program_that_is_not_installed_is_named_in_one_line():
    from roadprofile.lcm_util import MissingProgram, real_lcm_binary
    with pytest.raises(MissingProgram) as exc:
        real_lcm_binary("lcm-no-such-program")
    assert "lcm-no-such-program not found" in str(exc.value) and "\n" not in str(exc.value)
