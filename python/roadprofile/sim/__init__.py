"""The simulated plant: a half-car driving over a road, with imperfect sensors, on LCM."""
