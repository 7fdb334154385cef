"""The tools with a config whose estimator.mode is kalman: calibration works as with the default
mode (its passes use the complementary mode's offline track, the same numbers), and --offline, which
has no smoother in mode kalman yet, is refused with one line and exit 2 rather than run wrong."""

import subprocess

import numpy as np

from roadprofile.lcm_util import lcm_env
from test_calibration import TRUE, calibrate, perturbed  # noqa: F401 (a fixture)


def test_calibration_from_a_kalman_config_recovers_the_geometry(bin_dir, sim_log, perturbed, tmp_path):
    config = tmp_path / "kalman.yaml"
    config.write_text(perturbed.read_text().replace("mode: complementary", "mode: kalman", 1))
    assert "mode: kalman" in config.read_text()
    logs = [sim_log(f"cal_ideal{v}", "--road", "bump", "--speed-kph", v, "--ideal", "--seed", "3") for v in ("20", "40")]
    r, res = calibrate(bin_dir, config, logs, tmp_path)
    assert r.returncode == 0, r.stderr
    err = np.abs(np.array(res["solved"][:3]) - TRUE)
    assert np.degrees(err[0]) < 0.01 and err[1] < 0.001 and err[2] < 0.001, err


def test_offline_in_mode_kalman_is_refused_in_one_line(bin_dir, sim_log, tmp_path):
    log = sim_log("bump30", "--road", "bump", "--speed-kph", "30")
    out = tmp_path / "o.lcmlog"
    r = subprocess.run([str(bin_dir / "roadprofile-estimator"), "--mode", "kalman", "--offline", "--replay", str(log),
                        "--output", str(out)], capture_output=True, text=True, env=lcm_env())
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "--offline" in r.stderr and "kalman" in r.stderr
    assert not out.exists()
