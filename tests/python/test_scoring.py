"""The scorer's high-pass against analytic signals: what it keeps and what it removes."""

import numpy as np
import pytest

from roadprofile.scoring import HIGHPASS_WAVELENGTH_M, highpass_distance, position_drift_10m


def _rms_inside(grid, hp, margin_m=1.0):
    m = (grid > grid.min() + margin_m) & (grid < grid.max() - margin_m)
    return float(np.sqrt(np.mean(hp[m] ** 2)))


def test_a_slow_drift_of_the_error_scores_as_nothing_up_to_the_ends():
    # GIVEN: 200 m of error that is a 0.1 m drift over a 400 m wavelength, ending mid-slope
    x = np.arange(0.0, 200.0, 0.005)
    e = 0.1 * np.sin(2 * np.pi * x / 400.0 + 0.3)
    # WHEN: high-passed at 20 m
    grid, hp = highpass_distance(x, e)
    # THEN: a 4th-order Butterworth passes |H| = (20/400)^4 of it: 1e-6 m; the ends add no kink
    assert _rms_inside(grid, hp) < 2e-5


def test_a_short_wave_error_is_kept_at_its_amplitude():
    # GIVEN: a 1 mm error at a 5 m wavelength on top of a slow drift
    x = np.arange(0.0, 200.0, 0.005)
    e = 1e-3 * np.sin(2 * np.pi * x / 5.0) + 0.05 * x / 200.0
    grid, hp = highpass_distance(x, e)
    # THEN: zero phase, |H(5 m)| = 1 / sqrt(1 + (5/20)^8): the RMS of the sine, 0.707 mm
    expected = 1e-3 / np.sqrt(2) / np.sqrt(1 + (5.0 / HIGHPASS_WAVELENGTH_M) ** 8)
    assert abs(_rms_inside(grid, hp) - expected) < 0.01 * expected


def test_the_position_drift_is_the_worst_10_m_and_says_where_it_starts():
    # GIVEN: a position error that is flat except for a 10 cm ramp between 50 and 60 m of
    # travel, and a 2 cm one between 120 and 125 m
    x = np.arange(0.0, 200.0, 0.01)
    e = 0.10 * np.clip((x - 50.0) / 10.0, 0.0, 1.0) + 0.02 * np.clip((x - 120.0) / 5.0, 0.0, 1.0)
    # WHEN: scored in 10 m windows
    drift_cm, at_m = position_drift_10m(x, e)
    # THEN: only the window from 50 m holds the whole first ramp
    assert abs(drift_cm - 10.0) < 0.01
    assert abs(at_m - 50.0) < 0.02


def test_the_position_drift_of_a_drive_shorter_than_10_m_is_none():
    x = np.arange(0.0, 8.0, 0.01)
    assert position_drift_10m(x, 0.01 * x) == (0.0, None)


@pytest.mark.parametrize("wavelength_m", [20.0, 91.44])
def test_a_long_grid_high_passed_in_chunks_is_the_whole_grid_high_passed(wavelength_m):
    # The chunks' margins (10 wavelengths) hold the filter's whole response: they join to rounding.
    from roadprofile.scoring import _highpass_grid
    rng = np.random.default_rng(1)
    n = 300_000  # 6 km at 2 cm
    x = np.cumsum(rng.normal(size=n)) * 1e-4 + 1e-3 * np.sin(np.arange(n) * 0.02 * 2 * np.pi / 7.0)
    whole = _highpass_grid(x, wavelength_m, 0.02, chunk=1 << 30)
    chunked = _highpass_grid(x, wavelength_m, 0.02, chunk=50_000)
    assert np.abs(chunked - whole).max() < 1e-9 * np.abs(whole).max()
    # and it is a high-pass: the 7 m sine passes, the random walk's long waves do not
    assert np.std(whole) < 0.1 * np.std(x)
