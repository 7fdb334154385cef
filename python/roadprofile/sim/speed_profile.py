"""Longitudinal motion: a piecewise-linear speed v(t), its exact distance s(t) and acceleration."""

from __future__ import annotations

import numpy as np


class SpeedProfile:
    """Speed through the points (t_i, v_i), linear between them, constant after the last.

    Distance is integrated exactly (piecewise quadratic), so s(t) is the true path position.
    """

    def __init__(self, times_s, speeds_mps):
        t = np.asarray(times_s, float)
        v = np.asarray(speeds_mps, float)
        if t.ndim != 1 or t.size < 1 or t.size != v.size:
            raise ValueError("a speed profile needs matching time and speed lists")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("speed profile times must start at 0 and increase strictly")
        if np.any(v < 0) or not np.all(np.isfinite(v)):
            raise ValueError("speeds must be finite and >= 0 (the plant drives forward)")
        self.t, self.v = t, v
        self.a = np.append(np.diff(v) / np.diff(t), 0.0) if t.size > 1 else np.zeros(1)
        seg = np.diff(t)
        self.s = np.concatenate([[0.0], np.cumsum(v[:-1] * seg + 0.5 * self.a[:-1] * seg**2)])

    @classmethod
    def constant(cls, speed_mps: float):
        return cls([0.0], [speed_mps])

    @classmethod
    def braking(cls, start_speed_mps: float, decel_mps2: float, brake_at_s: float, to_speed_mps: float = 0.0):
        """Constant speed, then constant deceleration from brake_at_s down to to_speed_mps."""
        if decel_mps2 <= 0:
            raise ValueError("--brake-mps2 must be positive")
        t_stop = brake_at_s + (start_speed_mps - to_speed_mps) / decel_mps2
        return cls([0.0, brake_at_s, t_stop], [start_speed_mps, start_speed_mps, to_speed_mps])

    @classmethod
    def stop_and_go(cls, start_speed_mps: float, decel_mps2: float, brake_at_s: float, stand_s: float,
                    accel_mps2: float):
        """Constant speed, braking to a stop, standing stand_s, accelerating back to the start speed."""
        if decel_mps2 <= 0 or accel_mps2 <= 0 or stand_s <= 0:
            raise ValueError("a stop and go needs --brake-mps2, --accel-mps2 and --stand-s positive")
        t_stop = brake_at_s + start_speed_mps / decel_mps2
        t_go = t_stop + stand_s
        return cls([0.0, brake_at_s, t_stop, t_go, t_go + start_speed_mps / accel_mps2],
                   [start_speed_mps, start_speed_mps, 0.0, 0.0, start_speed_mps])

    @classmethod
    def accelerating(cls, start_speed_mps, accel_mps2, at_s, to_speed_mps):
        t_end = at_s + (to_speed_mps - start_speed_mps) / accel_mps2
        return cls([0.0, at_s, t_end], [start_speed_mps, start_speed_mps, to_speed_mps])

    @classmethod
    def from_csv(cls, path: str):
        try:
            data = np.genfromtxt(path, delimiter=",", names=True)
            return cls(np.atleast_1d(data["time_s"]), np.atleast_1d(data["speed_mps"]))
        except (ValueError, KeyError, IndexError) as exc:
            raise ValueError(f"{path}: a speed CSV needs the columns time_s,speed_mps ({exc})") from exc

    def _segment(self, t):
        return np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 1)

    def speed_mps(self, t):
        t = np.asarray(t, float)
        i = self._segment(t)
        return self.v[i] + self.a[i] * (t - self.t[i])

    def accel_mps2(self, t):
        return self.a[self._segment(np.asarray(t, float))]

    def distance_m(self, t):
        t = np.asarray(t, float)
        i = self._segment(t)
        tau = t - self.t[i]
        return self.s[i] + self.v[i] * tau + 0.5 * self.a[i] * tau**2

    def end_time_s(self):
        """Time after which nothing changes (the last breakpoint)."""
        return float(self.t[-1])
