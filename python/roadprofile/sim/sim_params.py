"""Simulation parameters (the config's `simulation:` section): integration and sensor imperfections.

Every default names its source. Datasheet values are marked as such; the rest are assumptions of
a typical installation, stated so that anyone can change them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass
class SimParams:
    # Integration: exact discretisation of the half-car, inputs linear over each sub-step.
    substep_s: float = 0.0001
    tyre_lift_off: bool = True
    # Laser: Corrsys-Datron HF-500C class. Noise and resolution are assumptions of the order of
    # such triangulation sensors' specifications (0.1 mm noise, 0.01 mm output resolution).
    laser_noise_std_m: float = 0.0001
    laser_quantisation_m: float = 0.00001
    laser_dropout_probability: float = 0.001     # per sample (dark or wet spots), assumption
    laser_dropout_mean_samples: float = 3.0      # dropouts come in short bursts, assumption
    # Accelerometers (IMU and corners): Analog Devices ADXL327 datasheet noise density 250 ug/rtHz.
    accel_noise_density_mps2_per_rthz: float = 0.00245
    accel_bias_std_mps2: float = 0.05            # residual 0 g offset after mounting (~5 mg), assumption
    accel_bias_drift_mps2_per_rts: float = 0.0005  # slow thermal random walk, assumption
    # 16-bit ADC over +-10 V (dSpace) at the ADXL327's 420 mV/g: 0.73 mg per count.
    accel_quantisation_mps2: float = 0.007
    # The IMU's case pitched against the body (nose down positive), as mounted: its x
    # accelerometer reads g sin(angle) more (1 deg: 0.17 m/s^2), which no datasheet bias includes.
    # Default 0: the estimator's config assumes a level mount (its wide offset prior covers this).
    imu_pitch_misalignment_deg: float = 0.0
    # Gyro: Bosch YRS3 class automotive MEMS rate sensor (assumed 0.011 deg/s/rtHz, 0.1 deg/s bias).
    gyro_noise_density_radps_per_rthz: float = 0.0002
    gyro_bias_std_radps: float = 0.0017
    gyro_bias_drift_radps_per_rts: float = 0.00002
    gyro_quantisation_radps: float = 0.0001
    # GPS speed: 5 Hz Garmin-class receiver, 0.05 m/s typical speed accuracy; latency is
    # sensors.speed_latency_s.
    speed_noise_std_mps: float = 0.05
    speed_dropout_probability: float = 0.01

    @classmethod
    def from_dict(cls, d: dict, source: str = "config") -> "SimParams":
        names = {f.name for f in dataclasses.fields(cls)}
        for key in d:
            if key not in names:
                import difflib
                close = difflib.get_close_matches(key, names, n=1)
                hint = f" (did you mean 'simulation.{close[0]}'?)" if close else ""
                raise ValueError(f"{source}: config key 'simulation.{key}' is not a known key{hint}")
        for name in names:
            if name not in d:
                raise ValueError(f"{source}: config key 'simulation.{name}' is missing")
        p = cls(**{k: (bool(v) if k == "tyre_lift_off" else float(v)) for k, v in d.items()})
        if not 0 < p.substep_s <= 0.001:
            raise ValueError(f"{source}: simulation.substep_s must be in (0, 0.001] s")
        return p

    def ideal(self) -> "SimParams":
        """All imperfections off (noise, bias, drift, quantisation, dropouts)."""
        keep = {"substep_s", "tyre_lift_off"}
        return dataclasses.replace(self, **{f.name: 0.0 for f in dataclasses.fields(self) if f.name not in keep})
