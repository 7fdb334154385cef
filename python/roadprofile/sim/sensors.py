"""Sensor imperfection models: white noise from a density, a per-run bias, a random-walk bias
drift, quantisation and bursty dropouts. Stateful, so a long run is generated in chunks with the
same result as in one piece."""

from __future__ import annotations

import numpy as np


class NoisyChannel:
    """y = quantise(x + bias0 + drift(t) + white), for arrays of shape (n, *shape)."""

    def __init__(self, rng: np.random.Generator, rate_hz: float, shape=(), noise_density=0.0,
                 noise_std=None, bias_std=0.0, drift_per_rts=0.0, quantisation=0.0):
        self.rng = rng
        self.shape = tuple(shape)
        self.dt = 1.0 / rate_hz
        # White noise of one-sided density N (unit/rtHz) sampled at fs has std N * sqrt(fs / 2).
        self.white_std = noise_std if noise_std is not None else noise_density * np.sqrt(rate_hz / 2.0)
        self.drift_step_std = drift_per_rts * np.sqrt(self.dt)
        self.quantisation = quantisation
        self.bias = rng.normal(0.0, bias_std, size=self.shape) if bias_std > 0 else np.zeros(self.shape)

    def apply(self, x: np.ndarray) -> np.ndarray:
        n = x.shape[0]
        y = x + self.bias
        if self.drift_step_std > 0:
            walk = np.cumsum(self.rng.normal(0.0, self.drift_step_std, size=(n,) + self.shape), axis=0)
            y = y + walk
            self.bias = self.bias + walk[-1]
        if self.white_std > 0:
            y = y + self.rng.normal(0.0, self.white_std, size=(n,) + self.shape)
        if self.quantisation > 0:
            y = np.round(y / self.quantisation) * self.quantisation
        return y


class Dropouts:
    """A two-state (Gilbert) process: a sample drops with long-run probability p, in bursts of
    mean length `mean_len` samples."""

    def __init__(self, rng: np.random.Generator, probability: float, mean_len: float = 1.0):
        self.rng = rng
        self.p = probability
        self.p_end = 1.0 / max(mean_len, 1.0)
        self.p_start = 0.0 if probability <= 0 else probability * self.p_end / max(1e-12, 1.0 - probability)
        self.dropped = False

    def mask(self, n: int) -> np.ndarray:
        """True where the sample is lost."""
        if self.p <= 0:
            return np.zeros(n, bool)
        u = self.rng.random(n)
        out = np.empty(n, bool)
        d = self.dropped
        for i in range(n):  # short loop per chunk; bursts need the previous state
            d = (u[i] >= self.p_end) if d else (u[i] < self.p_start)
            out[i] = d
        self.dropped = d
        return out
