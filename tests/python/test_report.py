"""`roadprofile report`: the HTML page of a drive's roughness, looked at in a real headless
Chromium (the figures must render, not only be referenced), and its refusals."""

import re
import shutil
import subprocess
import sys

import numpy as np

from roadprofile.lcm_util import lcm_env

ORANGE = (1.0, 0.498, 0.055)  # matplotlib's tab:orange: the fused track's IRI bars
BLUE = (0.122, 0.467, 0.706)  # tab:blue: the profile's line and the true road's bars


def report(*args):
    return subprocess.run([sys.executable, "-m", "roadprofile.cli", "report", *map(str, args)],
                          capture_output=True, text=True)


def screenshot(page, shot, profile_dir):
    chromium = shutil.which("chromium")
    assert chromium, "chromium is missing: tools/bootstrap installs it (apt package chromium)"
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile_dir}", "--hide-scrollbars", "--window-size=1200,2000",
                        f"--screenshot={shot}", page.as_uri()], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    import matplotlib.image
    return matplotlib.image.imread(str(shot))[..., :3]


def pixels_near(img, rgb, tol=0.06):
    return int(np.sum(np.all(np.abs(img - np.array(rgb)) < tol, axis=-1)))


def test_the_report_renders_its_figures_in_a_headless_browser(bin_dir, sim_log, tmp_path):
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    est = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(est)],
                          env=lcm_env()).returncode == 0
    r = report(est, "-o", tmp_path / "rep", "-q")
    assert r.returncode == 0, r.stderr
    page = tmp_path / "rep" / "report.html"
    text = page.read_text()
    # The summary: an ISO C road is classed C; six whole 100 m segments have an IRI.
    assert re.search(r"ISO 8608 class</th><td>C \(", text), text[:3000]
    assert "6 of 7 (100 m each)" in text
    assert sorted(p.name for p in (tmp_path / "rep").glob("*.png")) == ["01_est_iri.png", "01_est_profile.png",
                                                                       "01_est_psd.png"]
    img = screenshot(page, tmp_path / "shot.png", tmp_path / "chromium")
    orange, blue = pixels_near(img, ORANGE), pixels_near(img, BLUE)
    assert orange > 5000 and blue > 2000, (orange, blue)
    # The same page with its images' data removed shows none of it: the check sees the figures.
    blank = tmp_path / "rep" / "blank.html"
    blank.write_text(re.sub(r'src="data:image/png;base64,[^"]*"', 'src="data:image/png;base64,"', text))
    img = screenshot(blank, tmp_path / "blank.png", tmp_path / "chromium")
    assert pixels_near(img, ORANGE) < 50 and pixels_near(img, BLUE) < 50


def test_the_report_refuses_a_log_without_a_profile_and_writes_nothing(sim_log, tmp_path):
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    r = report(log, "-o", tmp_path / "rep")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "ROAD_PROFILE" in r.stderr, r.stderr
    assert not (tmp_path / "rep").exists()
