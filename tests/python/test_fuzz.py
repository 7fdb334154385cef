"""The libFuzzer targets (ASan + UBSan) over every path that turns bus or log bytes into estimator
input: the committed crash regressions, then a short run of each target from the seed corpus.
`./tools/fuzz SECONDS` runs them longer."""

import os
import subprocess

import pytest

from conftest import BUILD, ROOT

FUZZ_BUILD = BUILD / "fuzz"
TARGETS = {"fuzz_estimator_messages": "messages", "fuzz_log_reader": "logs"}


@pytest.fixture(scope="module")
def fuzzers():
    import sysconfig
    site = sysconfig.get_paths()["purelib"]
    subprocess.run(["cmake", "-S", str(ROOT / "tests" / "fuzz"), "-B", str(FUZZ_BUILD), "-G", "Ninja",
                    "-DCMAKE_CXX_COMPILER=clang++", f"-DRP_MAIN_BUILD={BUILD}", f"-DCMAKE_PREFIX_PATH={site}"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(FUZZ_BUILD), "-j2"], check=True, capture_output=True)
    return {t: FUZZ_BUILD / t for t in TARGETS}


def env():
    from roadprofile.lcm_util import lcm_env
    return dict(lcm_env(), ASAN_OPTIONS="detect_leaks=1", UBSAN_OPTIONS="print_stacktrace=1")


def test_crash_regressions_stay_fixed(fuzzers):
    regressions = sorted(str(p) for p in (ROOT / "tests" / "fuzz" / "regressions").iterdir())
    assert regressions
    for target in fuzzers.values():
        r = subprocess.run([str(target), *regressions], capture_output=True, text=True, env=env())
        assert r.returncode == 0, r.stderr[-3000:]


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_short_fuzz_run_finds_no_crash_and_no_sanitizer_report(fuzzers, target, tmp_path):
    corpus = ROOT / "tests" / "fuzz" / "corpus" / TARGETS[target]
    r = subprocess.run([str(fuzzers[target]), "-max_total_time=25", "-rss_limit_mb=2048", "-seed=1",
                        f"-artifact_prefix={tmp_path}/", str(tmp_path), str(corpus)],
                       capture_output=True, text=True, env=env(), timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Done" in r.stderr
    assert not list(tmp_path.glob("crash-*")) and not list(tmp_path.glob("leak-*"))
