"""`roadprofile roughness`: the IRI per segment from a CSV profile and from an estimator log, against
the closed form of a sinusoid and against the IRI of the simulated road itself."""

import json
import subprocess
import sys

import numpy as np

from roadprofile.lcm_util import lcm_env


def roughness(*args):
    return subprocess.run([sys.executable, "-m", "roadprofile.cli", "roughness", *map(str, args)],
                          capture_output=True, text=True)


def closed_form_iri_m_per_km(amplitude_m, wavelength_m):
    # The golden car's steady response to the 250 mm moving average's slope: (2/pi) |H(jw)| S.
    k1, k2, c, mu, v = 653.0, 63.3, 6.0, 0.15, 80 / 3.6
    a = np.array([[0, 1, 0, 0], [-k2, -c, k2, c], [0, 0, 0, 1], [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    b = np.array([0, 0, 0, k1 / mu])
    h = np.linalg.solve(1j * 2 * np.pi * v / wavelength_m * np.eye(4) - a, b)
    u = np.pi * 0.25 / wavelength_m
    return 2 / np.pi * abs(h[0] - h[2]) * amplitude_m * 2 * np.pi / wavelength_m * np.sin(u) / u * 1e3


def test_a_sinusoidal_csv_profile_has_the_closed_form_iri_in_every_segment(tmp_path):
    x = np.arange(0.0, 1000.0, 0.02)
    csv = tmp_path / "sine.csv"
    csv.write_text("distance_m,height_m\n" + "\n".join(f"{a:.3f},{0.002 * np.sin(2 * np.pi * a / 5.0):.7f}" for a in x))
    r = roughness(csv, "--json", tmp_path / "r.json", "--csv", tmp_path / "r.csv")
    assert r.returncode == 0, r.stderr
    segs = json.loads((tmp_path / "r.json").read_text())["inputs"][0]["tracks"]["profile"]["segments"]
    assert [(s["start_m"], s["end_m"]) for s in segs] == [(100.0 * k, 100.0 * (k + 1)) for k in range(10)]
    expected = closed_form_iri_m_per_km(0.002, 5.0)
    for s in segs[1:]:  # after the start's transient
        assert abs(s["iri_m_per_km"] - expected) < 0.01 * expected, (s, expected)
        assert s["valid_fraction"] > 0.99
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 11


def test_the_estimators_profile_has_the_iri_of_the_road_it_drove(bin_dir, sim_log, tmp_path):
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    out = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(out)],
                          env=lcm_env()).returncode == 0
    r = roughness(out, "--json", tmp_path / "r.json")
    assert r.returncode == 0, r.stderr
    tracks = json.loads((tmp_path / "r.json").read_text())["inputs"][0]["tracks"]
    truth = tracks["true road (LASER_1)"]["segments"]
    for sid in ("LASER_1", "LASER_2"):
        for est, true in zip(tracks[sid]["segments"][1:], truth[1:]):
            if est["iri_m_per_km"] is None or true["iri_m_per_km"] is None:
                continue
            assert abs(est["iri_m_per_km"] - true["iri_m_per_km"]) < 0.03 * true["iri_m_per_km"], (sid, est, true)
            assert abs(est["mean_speed_kph"] - 50.0) < 1.0


def test_inputs_it_cannot_read_are_one_line_each(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    r = roughness(bad, tmp_path / "missing.lcmlog")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and "distance_m" in lines[0] and "missing.lcmlog" in lines[1], r.stderr


def test_an_iso_8608_road_is_classified_with_its_own_gd_and_waviness(tmp_path):
    # The plant's ISO 8608 synthesis (random phases, Gd(n) = Gd(n0) (n / n0)^-2) of each class's
    # geometric mean: the fit finds it over the band it states.
    from roadprofile.sim.roads import ISO8608_GD_N0_M3, IsoRandomRoad
    for road_class in ("B", "D"):
        road = IsoRandomRoad(road_class, length_m=2000.0, seed=7, spacing_m=0.01)
        x = np.arange(5.0, 1995.0, 0.05)
        csv = tmp_path / f"{road_class}.csv"
        csv.write_text("distance_m,height_m\n" + "\n".join(f"{a:.3f},{b:.7f}" for a, b in zip(x, road.height_m(x))))
        r = roughness(csv, "--json", tmp_path / "r.json", "-q")
        assert r.returncode == 0, r.stderr
        iso = json.loads((tmp_path / "r.json").read_text())["inputs"][0]["tracks"]["profile"]["iso8608"]
        assert iso["class"] == road_class
        assert abs(np.log(iso["gd_n0_m3"] / ISO8608_GD_N0_M3[road_class])) < np.log(1.25), iso
        assert abs(iso["free_waviness"] - 2.0) < 0.15, iso
        assert iso["band_m"][0] >= 1 / 2.83 - 1e-9 and iso["band_m"][1] <= 1 / 0.011 + 1e-6


def test_the_estimator_publishes_each_lasers_iri_per_completed_segment(bin_dir, sim_log, tmp_path):
    # ROAD_ROUGHNESS (live and in replay, the same node): the segments of 10 m and 100 m of each
    # laser, from the core's IRI filter; the 100 m ones agree with `roadprofile roughness` on the
    # same output, which puts the whole track on its grid at once.
    import lcm
    from roadprofile import road_roughness_t
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    out = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(out)],
                          env=lcm_env()).returncode == 0
    live = [road_roughness_t.decode(e.data) for e in lcm.EventLog(str(out), "r") if e.channel == "ROAD_ROUGHNESS"]
    for sid in ("LASER_1", "LASER_2"):
        short = [m for m in live if m.sensor_id == sid and m.end_m - m.start_m == 10.0]
        assert [m.start_m for m in short] == [10.0 * k for k in range(len(short))] and len(short) >= 60
        assert all(m.valid and 0 < m.iri_m_per_km < 30 for m in short[2:])
    r = roughness(out, "--json", tmp_path / "r.json", "-q")
    assert r.returncode == 0, r.stderr
    tracks = json.loads((tmp_path / "r.json").read_text())["inputs"][0]["tracks"]
    for sid in ("LASER_1", "LASER_2"):
        offline = {s["start_m"]: s["iri_m_per_km"] for s in tracks[sid]["segments"]}
        long = [m for m in live if m.sensor_id == sid and m.end_m - m.start_m == 100.0]
        assert len(long) == 6
        for m in long:
            assert m.valid and abs(m.iri_m_per_km - offline[m.start_m]) < 0.01 * offline[m.start_m], (m.start_m, m.iri_m_per_km)


def test_export_fuses_the_lasers_on_a_grid_marks_gaps_and_keeps_the_roads_iri(bin_dir, sim_log, tmp_path):
    import lcm
    from roadprofile import road_profile_t
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    est = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(est)],
                          env=lcm_env()).returncode == 0
    # Both lasers lose 200-205 m of road: a gap that must be marked, not filled.
    cut = tmp_path / "cut.lcmlog"
    w = lcm.EventLog(str(cut), "w", overwrite=True)
    for e in lcm.EventLog(str(est), "r"):
        data = e.data
        if e.channel == "ROAD_PROFILE":
            m = road_profile_t.decode(data)
            if 200.0 <= m.distance_m <= 205.0:
                m.valid = False
                data = m.encode()
        w.write_event(e.timestamp, e.channel, data)
    w.close()
    out = tmp_path / "profile.csv"
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "export", str(cut), "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("#")]
    assert any("km/h" in ln for ln in header) and any("roadprofile export" in ln for ln in header)
    rows = [ln.split(",") for ln in lines if not ln.startswith("#")]
    assert rows[0] == ["distance_m", "height_m", "lasers", "valid"]
    x = np.array([float(a[0]) for a in rows[1:]])
    assert np.allclose(np.diff(x), 0.05, atol=1e-6)
    gap = [a for a in rows[1:] if 200.2 < float(a[0]) < 204.8]
    assert gap and all(a[1] == "" and a[3] == "0" for a in gap)
    both = [a for a in rows[1:] if 300.0 < float(a[0]) < 400.0]
    assert np.mean([a[2] == "2" for a in both]) > 0.9  # the lasers overlap along the drive
    # The exported profile has the road's IRI (the roughness tool reads it back).
    r = roughness(out, "--json", tmp_path / "r.json", "-q")
    assert r.returncode == 0, r.stderr
    segs = json.loads((tmp_path / "r.json").read_text())["inputs"][0]["tracks"]["profile"]["segments"]
    r2 = roughness(est, "--json", tmp_path / "t.json", "-q")
    truth = json.loads((tmp_path / "t.json").read_text())["inputs"][0]["tracks"]["true road (LASER_1)"]["segments"]
    for s, t in zip(segs[3:6], truth[3:6]):
        assert abs(s["iri_m_per_km"] - t["iri_m_per_km"]) < 0.03 * t["iri_m_per_km"], (s, t)
    assert segs[2]["valid_fraction"] < 0.96  # the 5 m gap is in 200-300 m
    # ERD and CRG cannot mark a gap: refused, nothing written, unless it is bridged (and listed).
    erd = tmp_path / "cut.erd"
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "export", str(cut), "-o", str(erd)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--fill-gaps-m" in r.stderr, r.stderr
    assert not erd.exists()
    r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "export", str(cut), "-o", str(erd),
                        "--fill-gaps-m", "6"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    history = [ln for ln in erd.read_text().splitlines() if ln.startswith("HISTORY")]
    assert any("1 gaps bridged" in ln and "200." in ln for ln in history), history
    from roadprofile.export import read_erd
    xe, he = read_erd(str(erd))
    inside = (xe > 200.2) & (xe < 204.8)
    assert inside.sum() > 80 and np.allclose(np.diff(he[inside], 2), 0.0, atol=3e-8)  # a straight line (to ERD's 10 nm)


def test_csv_erd_and_crg_exports_read_back_to_a_micrometre(bin_dir, sim_log, tmp_path):
    # CSV and ERD through this package's readers, CRG through ASAM's OpenCRG C loader (pycrg)
    # with the file's modifiers applied, each against the fused profile computed from the log.
    import pycrg
    from roadprofile.export import fused_profile, read_crg, read_erd
    from roadprofile.logstream import stream_log
    from roadprofile.roughness import _csv_profile
    log = sim_log("iri_isoC", "--road", "iso-C", "--road-length-m", "650", "--speed-kph", "50", "--seed", "4")
    est = tmp_path / "est.lcmlog"
    assert subprocess.run([str(bin_dir / "roadprofile-estimator"), "--quiet", "--replay", str(log), "-o", str(est)],
                          env=lcm_env()).returncode == 0
    p = fused_profile(stream_log(str(est)), 0.05)
    assert p.grid.size > 12000 and np.isfinite(p.height).all()
    readers = {"csv": _csv_profile, "erd": read_erd, "crg": read_crg}
    for fmt, read in readers.items():
        out = tmp_path / f"profile.{fmt}"
        r = subprocess.run([sys.executable, "-m", "roadprofile.cli", "export", str(est), "-o", str(out)],
                           capture_output=True, text=True)
        assert r.returncode == 0, (fmt, r.stderr)
        x, h = read(str(out))
        assert x.size == p.grid.size, fmt
        assert np.max(np.abs(x - p.grid)) < 1e-6 and np.max(np.abs(h - p.height)) < 1e-6, fmt
    header = pycrg.read_header(str(tmp_path / "profile.crg"))
    text = (tmp_path / "profile.crg").read_text(errors="replace")
    assert "$ROAD_CRG_MODS" in text and "refline_offset_z" in text and header is not None
    # Its IRI is the log's fused track's.
    r = roughness(est, tmp_path / "profile.crg", "--json", tmp_path / "r.json", "-q")
    assert r.returncode == 0, r.stderr
    inputs = json.loads((tmp_path / "r.json").read_text())["inputs"]
    fused = [s["iri_m_per_km"] for s in inputs[0]["tracks"]["fused"]["segments"]]
    crg = [s["iri_m_per_km"] for s in inputs[1]["tracks"]["profile"]["segments"]]
    both = [(a, b) for a, b in zip(fused[1:], crg[1:]) if a is not None or b is not None]
    assert len(both) >= 5 and all(a is not None and abs(a - b) < 1e-6 * a for a, b in both), (fused, crg)


def test_a_csv_with_nan_unsorted_distance_or_shorter_than_a_segment_is_one_line(tmp_path):
    x = np.arange(0.0, 300.0, 0.05)
    h = 0.001 * np.sin(x)
    cases = {"nan": (x, np.where(np.arange(x.size) == 1000, np.nan, h), "line 1002"),
             "unsorted": (np.where(np.arange(x.size) == 2000, 50.0, x), h, "line 2002"),
             "short": (x[:600], h[:600], "shorter than one segment")}
    for name, (xs, hs, expected) in cases.items():
        f = tmp_path / f"{name}.csv"
        f.write_text("distance_m,height_m\n" + "\n".join(f"{a:.3f},{b:.7f}" for a, b in zip(xs, hs)) + "\n")
        r = roughness(f, "--json", tmp_path / f"{name}.json")
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and expected in r.stderr, (name, r.stderr)
        assert not (tmp_path / f"{name}.json").exists()
