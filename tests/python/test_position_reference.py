"""The position benchmark's reference speed filters against analytic cases."""

import numpy as np

from roadprofile.bench.position_reference import gps_mean_speed, kalman_speed_distance


def drive(seconds=10.0, rate_hz=200.0, gps_hz=5.0):
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    v = 8.0 + 0.5 * np.sin(0.3 * t)
    # The mean acceleration over each step: Euler integration of it gives the true speed exactly.
    a = np.concatenate([[0.0], np.diff(v) / np.diff(t)])
    gt = t[:: int(rate_hz / gps_hz)]
    return t, v, a, gt


def test_the_kalman_filter_with_a_known_offset_and_no_accelerometer_noise_is_the_gps_mean():
    # With a perfect accelerometer (no noise, offset known) the Kalman filter weighs every GPS
    # sample alike: its speed is the mean GPS residual so far, late samples included.
    t, v, a, gt = drive()
    gv = np.interp(gt, t, v) + np.random.default_rng(1).normal(0.0, 0.05, gt.size)
    v_mean = gps_mean_speed(t, v, gt, gv, 0.1025)  # arrivals between two IMU samples
    v_kf, s_kf = kalman_speed_distance(t, a, gt, gv, 0.1025, 0.05, 0.0, 0.0, 0.0)
    ok = np.isfinite(v_kf)
    np.testing.assert_array_equal(ok, np.isfinite(v_mean))
    assert ok.sum() > 0.9 * t.size
    assert np.max(np.abs(v_kf[ok] - v_mean[ok])) < 1e-9


def test_the_kalman_filter_learns_an_accelerometer_offset_from_exact_gps():
    # An offset of 0.1 m/s^2 (2 sigma of the prior) and a GPS without noise: the offset is learnt
    # and the speed and the distance travelled follow the truth.
    t, v, a, gt = drive(seconds=20.0)
    gv = np.interp(gt, t, v)
    v_kf, s_kf = kalman_speed_distance(t, a + 0.1, gt, gv, 0.1, 0.05, 0.005, 0.05, 0.001)
    late = t > 10.0
    assert np.max(np.abs(v_kf[late] - v[late])) < 0.005
    s_true = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    err = s_kf - s_true
    assert abs((err[-1] - err[late][0])) < 0.02  # over the last 10 s (80 m)
