"""Issue #22, nothing lost: every tool checks its inputs before it touches an output, writes each
output whole or not at all (an older file stays byte for byte, no partial file under the final
name, no temporary file left), says what went wrong in one line and exits non-zero; no tool
writes over one of its inputs; and the bus is chosen as LCM's own tools choose it."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time

import pytest

from roadprofile.lcm_util import isolated_url, lcm_env

OLD = b"an older file that must survive\n"


def _small_file_limit():
    # A write error half-way (as a full disk gives): files may not grow past 64 kB. SIGXFSZ
    # would kill the process instead of failing the write.
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64_000, 64_000))


def _run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=kw.pop("env", lcm_env()), **kw)


def _one_line(r, *words):
    lines = [line for line in r.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in lines[0], lines[0]


def _only(folder, *names):
    """The folder holds these files and nothing else (no temporary file left behind)."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


@pytest.fixture
def old_output(tmp_path):
    out = tmp_path / "out" / "o.lcmlog"
    out.parent.mkdir()
    out.write_bytes(OLD)
    return out


@pytest.mark.parametrize("kind", ["text", "empty", "other project"])
def test_replay_of_a_non_log_is_refused_before_the_output_is_touched(bin_dir, tmp_path, old_output, kind):
    src = tmp_path / "in.lcmlog"
    if kind == "text":
        src.write_text("# not a log\n" * 100)
    elif kind == "empty":
        src.write_bytes(b"")
    else:
        import lcm
        log = lcm.EventLog(str(src), "w", overwrite=True)
        for i in range(200):
            log.write_event(1_700_000_000_000_000 + 5000 * i, "OTHER_PROJECT", b"\x00" * 40)
        log.close()
    r = _run([bin_dir / "roadprofile-estimator", "--replay", src, "--output", old_output])
    assert r.returncode == 2
    _one_line(r, str(src))
    if kind == "other project":
        assert "none of the input channels" in r.stderr and "IMU" in r.stderr
    assert old_output.read_bytes() == OLD
    _only(old_output.parent, "o.lcmlog")


def test_replay_onto_a_full_disk_fails_in_one_line_and_keeps_the_old_output(bin_dir, sim_log, old_output):
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    r = _run([bin_dir / "roadprofile-estimator", "--replay", log, "--output", old_output], preexec_fn=_small_file_limit)
    assert r.returncode == 1
    _one_line(r, "cannot write", str(old_output))
    assert "wrote" not in r.stderr
    assert old_output.read_bytes() == OLD
    _only(old_output.parent, "o.lcmlog")


def test_replay_into_a_folder_that_cannot_be_made_fails_in_one_line(bin_dir, sim_log, tmp_path):
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    (tmp_path / "a_file").write_text("x")
    r = _run([bin_dir / "roadprofile-estimator", "--replay", log, "--output", tmp_path / "a_file" / "o.lcmlog"])
    assert r.returncode == 1
    _one_line(r, "cannot write")


def test_sim_with_a_bad_config_keeps_the_log_it_would_replace(tmp_path, old_output):
    bad = tmp_path / "typo.yaml"
    bad.write_text("vehicel: {}\n")
    r = _run([sys.executable, "-m", "roadprofile.cli", "sim", "--config", bad, "--output", old_output, "--road", "bump"])
    assert r.returncode == 2
    _one_line(r, "typo.yaml")
    assert old_output.read_bytes() == OLD
    _only(old_output.parent, "o.lcmlog")


def test_sim_onto_a_full_disk_keeps_the_log_it_would_replace(old_output):
    r = _run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--output", old_output, "--road", "bump"],
             preexec_fn=_small_file_limit)
    assert r.returncode == 1
    _one_line(r, str(old_output))
    assert old_output.read_bytes() == OLD
    _only(old_output.parent, "o.lcmlog")


@pytest.fixture(scope="module")
def bump_logs(sim_log):
    return [sim_log(f"nl_cal{v}", "--road", "bump", "--speed-kph", v, "--seed", "3") for v in ("20", "40")]


def test_calibration_refuses_to_write_over_its_config(bin_dir, root, tmp_path, bump_logs):
    cfg = tmp_path / "mine.yaml"
    cfg.write_text((root / "config" / "paper_halfcar.yaml").read_text())
    before = cfg.read_bytes()
    for out in (cfg, tmp_path / "." / "mine.yaml"):
        r = _run([bin_dir / "roadprofile-calibrate", "--quiet", "--config", cfg, "--output", out, *bump_logs])
        assert r.returncode == 2
        _one_line(r, "input config")
        assert cfg.read_bytes() == before
    r = _run([bin_dir / "roadprofile-calibrate", "--quiet", "--config", cfg, "--csv", bump_logs[0],
              "--output", tmp_path / "c.yaml", *bump_logs])
    assert r.returncode == 2
    _one_line(r, "input log")


def test_calibrated_config_is_the_input_with_only_the_calibrated_values_changed(bin_dir, root, tmp_path, bump_logs):
    src = (root / "config" / "paper_halfcar.yaml").read_text()
    cfg = tmp_path / "mine.yaml"
    cfg.write_text(src)
    out = tmp_path / "calibrated.yaml"
    r = _run([bin_dir / "roadprofile-calibrate", "--quiet", "--config", cfg, "--output", out, *bump_logs])
    assert r.returncode == 0, r.stderr
    new = out.read_text().splitlines()
    header = [line for line in new[:40] if line.startswith("# Calibrated by") or line.startswith("#   ")]
    assert header and new[:len(header)] == header
    body, old = new[len(header):], src.splitlines()
    assert len(body) == len(old)
    changed = {a.split(":")[0].strip() for a, b in zip(body, old) if a != b}
    assert changed <= {"beam_angle_from_vertical_deg", "ahead_of_front_axle_m", "mount_height_m", "beam_angle_sigma_deg",
                       "ahead_of_front_axle_sigma_m", "mount_height_sigma_m", "laser_time_offset_s",
                       "accel_x_offset_mps2"}, changed
    assert "beam_angle_from_vertical_deg" in changed
    # Every comment and the plant's section are still there: the plant runs from it.
    assert [line for line in body if line.lstrip().startswith("#")] == [line for line in old if line.lstrip().startswith("#")]
    r = _run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--config", out, "--output", tmp_path / "s.lcmlog",
              "--road", "bump", "--duration-s", "2"])
    assert r.returncode == 0, r.stderr


def test_calibration_writes_all_its_outputs_or_none(bin_dir, root, tmp_path, bump_logs):
    (tmp_path / "a_file").write_text("x")
    out = tmp_path / "calibrated.yaml"
    r = _run([bin_dir / "roadprofile-calibrate", "--quiet", "--output", out, "--json",
              tmp_path / "a_file" / "r.json", *bump_logs])
    assert r.returncode == 1
    _one_line(r, "cannot write", "r.json")
    assert "calibrated config:" not in r.stdout
    assert not out.exists()
    _only(tmp_path, "a_file")


@pytest.mark.parametrize("args", [
    ["spy", "--text", "--config", "{typo}"],
    ["spy", "--text", "--lcm-url", "bogus://x", "--duration-s", "1"],
    ["spy", "--text", "--log", "{text}"],
    ["spy", "--text", "--log", "{missing}"],
    ["plot", "{text}"],
    ["plot", "{empty}"],
    ["plot", "{missing}"],
    ["plot-calibration", "{empty}"],
    ["plot-calibration", "{text}"],
    ["plot-calibration", "{missing}"],
    ["sim", "--config", "{typo}", "--output", "{dir}/s.lcmlog"],
    ["sim", "--output", "{unwritable}/s.lcmlog", "--road", "bump", "--duration-s", "1"],
    ["sim", "--lcm-url", "bogus://x", "--road", "bump", "--duration-s", "1"],
    ["demo", "-o", "{unwritable}/demo"],
], ids=lambda a: " ".join(a))
def test_a_user_error_is_one_line_and_a_non_zero_exit(tmp_path, args):
    files = dict(typo=tmp_path / "typo.yaml", text=tmp_path / "notes.txt", empty=tmp_path / "empty.lcmlog",
                 missing=tmp_path / "missing.lcmlog", dir=tmp_path, unwritable=tmp_path / "a_file")
    files["typo"].write_text("vehicel: {}\n")
    files["text"].write_text("pass,kind\nnot, a log\n")
    files["empty"].write_bytes(b"")
    files["unwritable"].write_text("a file, so nothing can be made under it")
    argv = [a.format(**files) for a in args]
    r = _run([sys.executable, "-m", "roadprofile.cli", *argv], timeout=60)
    assert r.returncode != 0
    _one_line(r)


def test_lcm_default_url_is_honoured_as_lcm_tools_do(tmp_path):
    # The plant publishes and spy listens with no --lcm-url: both on $LCM_DEFAULT_URL, a private
    # bus that the config's URL is not.
    env = dict(lcm_env(), LCM_DEFAULT_URL=isolated_url())
    spy = subprocess.Popen([sys.executable, "-m", "roadprofile.cli", "spy", "--text", "--duration-s", "6"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(1.5)
    sim = _run([sys.executable, "-m", "roadprofile.cli", "sim", "--quiet", "--road", "bump", "--duration-s", "2"],
               env=env, timeout=60)
    assert sim.returncode == 0, sim.stderr
    out, err = spy.communicate(timeout=30)
    assert spy.returncode == 0, err
    rows = {line.split()[0]: line for line in out.splitlines() if line.split()}
    assert "IMU" in rows and "LASER_1" in rows, out
    assert os.environ.get("LCM_DEFAULT_URL") is None  # the test did not move this process's bus


def _on_a_full_filesystem(tmp_path, argv):
    """Runs argv with its output folder on a tmpfs of 256 kB (a mount namespace of its own, so
    the machine's mounts are untouched), after an old o.lcmlog was put there; returns (exit code,
    stderr, the old file's bytes afterwards, the folder's listing)."""
    import shlex
    import shutil
    unshare = shutil.which("unshare")
    assert unshare, "unshare (util-linux) is missing"
    full = tmp_path / "full"
    full.mkdir(parents=True)
    old = tmp_path / "old.bin"
    old.write_bytes(OLD)
    script = (f"mount -t tmpfs -o size=256k tmpfs {full} && cp {old} {full}/o.lcmlog && "
              f"{{ {' '.join(shlex.quote(str(a)) for a in argv)} 2> {tmp_path}/err; echo $? > {tmp_path}/rc; }}; "
              f"cat {full}/o.lcmlog > {tmp_path}/after; ls -A {full} > {tmp_path}/ls")
    ns = [unshare, "--mount", "--propagation", "private"] if os.geteuid() == 0 else [unshare, "-rm"]
    r = subprocess.run([*ns, "sh", "-c", script], capture_output=True, text=True, env=lcm_env())
    assert (tmp_path / "rc").exists(), f"could not make a tmpfs in a mount namespace: {r.stderr}"
    return (int((tmp_path / "rc").read_text()), (tmp_path / "err").read_text(), (tmp_path / "after").read_bytes(),
            (tmp_path / "ls").read_text().split())


def test_a_replay_and_an_export_onto_a_really_full_filesystem_keep_the_old_file(bin_dir, sim_log, tmp_path):
    # ENOSPC from a real filesystem, not a file-size limit: one line naming the file and the
    # reason, exit 1, the old file as it was, no temporary file left.
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    rc, err, after, listing = _on_a_full_filesystem(
        tmp_path / "a", [bin_dir / "roadprofile-estimator", "--quiet", "--replay", log, "--output", tmp_path / "a" / "full" / "o.lcmlog"])
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and "cannot write" in lines[0] and "No space left" in lines[0], err
    assert after == OLD and listing == ["o.lcmlog"]
    est = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(est)],
                          env=lcm_env()).returncode == 0
    rc, err, after, listing = _on_a_full_filesystem(
        tmp_path / "b", [sys.executable, "-m", "roadprofile.cli", "export", est, "--spacing-m", "0.001", "-o",
                         tmp_path / "b" / "full" / "o.lcmlog"])
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and "cannot write" in lines[0] and "No space left" in lines[0], err
    assert after == OLD and listing == ["o.lcmlog"]


def test_an_output_that_is_a_pipe_is_written_in_place_not_replaced(bin_dir, sim_log, tmp_path):
    # A device or a pipe (/dev/null, a FIFO to another program) as the output: written into, not
    # replaced by a renamed regular file (which, for /dev/null, would take the device away).
    import stat
    import threading
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    for name, argv in (("estimator", [bin_dir / "roadprofile-estimator", "--quiet", "--replay", log, "--output"]),
                       ("export", [sys.executable, "-m", "roadprofile.cli", "export", "--quiet", tmp_path / "est.lcmlog",
                                   "--output"])):
        if name == "export":
            assert _run([bin_dir / "roadprofile-estimator", "--quiet", "--replay", log, "-o",
                         tmp_path / "est.lcmlog"]).returncode == 0
        fifo = tmp_path / f"{name}.fifo"
        os.mkfifo(fifo)
        got = bytearray()
        reader = threading.Thread(target=lambda: got.extend(open(fifo, "rb").read()), daemon=True)
        reader.start()
        r = _run([*argv, fifo], timeout=120)
        reader.join(30)
        assert r.returncode == 0, r.stderr
        assert stat.S_ISFIFO(os.stat(fifo).st_mode), f"{name} replaced the pipe"
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(f".{name}.fifo")]
        if name == "estimator":
            assert got[:4] == b"\xed\xa1\xda\x01" and len(got) > 100_000  # an LCM log came through
        else:
            assert got.decode().splitlines()[0].startswith("# road profile from")
