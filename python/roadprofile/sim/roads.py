"""Road profiles as functions of path position x (m): height_m(x) and slope(x) = dz/dx.

Features add up, so a bump on a random road is ``RoadSum([IsoRandomRoad(...), Bump(...)])``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

# ISO 8608 displacement PSD geometric means Gd(n0) (m^3) at n0 = 0.1 cycles/m, classes A..H.
# (Not the class limits: the class of a road is the band around these means.)
ISO8608_GD_N0_M3 = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6, "E": 4096e-6,
                    "F": 16384e-6, "G": 65536e-6, "H": 262144e-6}
ISO8608_N0_CYCLES_PER_M = 0.1


class Road:
    length_m: float = np.inf  # where the road ends (np.inf: never)

    def height_m(self, x_m: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def slope(self, x_m: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class FlatRoad(Road):
    def height_m(self, x_m):
        return np.zeros_like(np.asarray(x_m, dtype=float))

    def slope(self, x_m):
        return np.zeros_like(np.asarray(x_m, dtype=float))


@dataclass
class Bump(Road):
    """The paper's eq. 5: z = H/2 (1 - cos(2 pi (x - start) / L)) for start <= x <= start + L."""

    start_m: float = 20.0
    height: float = 0.050
    length: float = 0.350

    def _phase(self, x_m):
        x = np.asarray(x_m, dtype=float) - self.start_m
        inside = (x >= 0.0) & (x <= self.length)
        return 2.0 * np.pi * x / self.length, inside

    def height_m(self, x_m):
        p, inside = self._phase(x_m)
        return np.where(inside, 0.5 * self.height * (1.0 - np.cos(p)), 0.0)

    def slope(self, x_m):
        p, inside = self._phase(x_m)
        return np.where(inside, 0.5 * self.height * np.sin(p) * 2.0 * np.pi / self.length, 0.0)


class IsoRandomRoad(Road):
    """ISO 8608 random road by spectral synthesis (random phases), seedable.

    One-sided displacement PSD Gd(n) = Gd(n0) (n / n0)^-2 for n in [1/length, 1/(2 dx)], with
    Gd(n0) the class's geometric mean. Each spatial frequency n_k = k / length of the FFT grid gets
    a cosine of amplitude sqrt(2 Gd(n_k) dn) and a uniform random phase; the grid is interpolated
    by a cubic spline (continuous slope for the tyre damper).
    """

    def __init__(self, road_class: str = "C", length_m: float = 500.0, seed: int = 0,
                 spacing_m: float = 0.01, start_m: float = 0.0, gd_n0_m3: float | None = None):
        road_class = road_class.upper()
        if gd_n0_m3 is None:
            if road_class not in ISO8608_GD_N0_M3:
                raise ValueError(f"ISO 8608 class must be one of {', '.join(ISO8608_GD_N0_M3)}, got {road_class!r}")
            gd_n0_m3 = ISO8608_GD_N0_M3[road_class]
        self.road_class = road_class
        self.gd_n0_m3 = gd_n0_m3
        self.start_m = start_m
        n = int(round(length_m / spacing_m))
        n += n % 2
        self.length_m = start_m + n * spacing_m
        rng = np.random.default_rng(seed)
        k = np.arange(n // 2 + 1)
        dn = 1.0 / (n * spacing_m)
        freq = k * dn
        psd = np.zeros_like(freq)
        psd[1:] = gd_n0_m3 * (freq[1:] / ISO8608_N0_CYCLES_PER_M) ** -2.0
        amp = np.sqrt(2.0 * psd * dn)
        amp[-1] = 0.0  # Nyquist bin: no well-defined phase
        coeff = amp * np.exp(1j * rng.uniform(0.0, 2.0 * np.pi, size=amp.shape)) * n / 2.0
        z = np.fft.irfft(coeff, n=n)
        z -= z[0]  # start level with the flat road before it
        self._x = start_m + np.arange(n + 1) * spacing_m
        self._z = np.append(z, z[0])  # periodic: close the loop
        # Fade in over the first 2 m so it joins a flat lead-in without a step in slope.
        ramp = np.clip((self._x - start_m) / 2.0, 0.0, 1.0)
        self._z *= 0.5 - 0.5 * np.cos(np.pi * ramp)
        self._spline = CubicSpline(self._x, self._z)
        self._dspline = self._spline.derivative()

    def height_m(self, x_m):
        x = np.asarray(x_m, dtype=float)
        inside = (x >= self._x[0]) & (x <= self._x[-1])
        return np.where(inside, self._spline(np.clip(x, self._x[0], self._x[-1])), 0.0)

    def slope(self, x_m):
        x = np.asarray(x_m, dtype=float)
        inside = (x >= self._x[0]) & (x <= self._x[-1])
        return np.where(inside, self._dspline(np.clip(x, self._x[0], self._x[-1])), 0.0)

    def grid(self):
        return self._x.copy(), self._z.copy()


class CsvRoad(Road):
    """A measured profile from a CSV with columns distance_m,height_m (header optional)."""

    def __init__(self, path: str):
        try:
            data = np.genfromtxt(path, delimiter=",", names=True)
            x, z = np.asarray(data["distance_m"], float), np.asarray(data["height_m"], float)
        except (ValueError, KeyError, IndexError) as exc:
            raise ValueError(f"{path}: a road CSV needs the columns distance_m,height_m ({exc})") from exc
        if x.size < 2 or np.any(np.diff(x) <= 0) or not np.all(np.isfinite(z)):
            raise ValueError(f"{path}: distance_m must increase strictly and heights must be finite")
        self._interp = PchipInterpolator(x, z, extrapolate=False)
        self._d = self._interp.derivative()
        self._x0, self._x1 = x[0], x[-1]
        self.length_m = float(x[-1])

    def height_m(self, x_m):
        return np.nan_to_num(self._interp(np.asarray(x_m, float)), nan=0.0)

    def slope(self, x_m):
        return np.nan_to_num(self._d(np.asarray(x_m, float)), nan=0.0)


class RoadSum(Road):
    def __init__(self, parts: list[Road]):
        self.parts = parts
        finite = [p.length_m for p in parts if np.isfinite(p.length_m)]
        self.length_m = max(finite) if finite else np.inf

    def height_m(self, x_m):
        return sum((p.height_m(x_m) for p in self.parts), np.zeros_like(np.asarray(x_m, float)))

    def slope(self, x_m):
        return sum((p.slope(x_m) for p in self.parts), np.zeros_like(np.asarray(x_m, float)))
