"""The simulated plant: the half-car (C++ dynamics in roadprofile._plant) driven along a road by a
speed profile, with the car's sensors sampled from its true motion.

Geometry (path frame X forward along the road, Z up; body pitch theta positive nose-down): the CG
is at X = s - l_f (s: front axle path position), Z = h_cg + z. A body point (bx forward of the CG,
bz above it) is at X_cg + bx cos(theta) + bz sin(theta), Z_cg - bx sin(theta) + bz cos(theta). A beam
tilted alpha forward from the body's -z axis points along (sin(alpha - theta), -cos(alpha - theta)):
its footprint is found by intersecting that ray with the road (Newton on the exact road), so it
moves along the road with pitch and with the distance itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadprofile import _plant
from roadprofile.sim.roads import Road
from roadprofile.sim.sensors import Dropouts, NoisyChannel
from roadprofile.sim.sim_params import SimParams
from roadprofile.sim.speed_profile import SpeedProfile

GRAVITY_MPS2 = 9.80665


@dataclass
class LaserGeometry:
    sensor_id: str
    channel: str
    ahead_of_front_axle_m: float
    mount_height_m: float
    beam_angle_from_vertical_deg: float
    range_min_m: float
    range_max_m: float


def beam_footprints(road: Road, mount_x, mount_z, beam_angle_world_rad, iterations=12):
    """Distance r along each beam from (mount_x, mount_z) to the road, and the footprint X.

    Solves mount_z - r cos(b) = road(mount_x + r sin(b)) by Newton's method (vectorised).
    """
    cb, sb = np.cos(beam_angle_world_rad), np.sin(beam_angle_world_rad)
    r = (mount_z - road.height_m(mount_x)) / cb
    for _ in range(iterations):
        x = mount_x + r * sb
        f = mount_z - r * cb - road.height_m(x)
        fp = -cb - road.slope(x) * sb
        r = r - f / fp
    x = mount_x + r * sb
    residual = np.max(np.abs(mount_z - r * cb - road.height_m(x)), initial=0.0)
    if residual > 1e-9:
        raise RuntimeError(f"beam/road intersection did not converge (residual {residual:.2e} m)")
    return r, x


class Plant:
    """Generates the sensor and truth samples of a drive, chunk by chunk."""

    def __init__(self, vehicle: dict, lasers: list[LaserGeometry], sensors: dict, sim: SimParams,
                 road: Road, speed: SpeedProfile, seed: int = 0, ideal: bool = False,
                 grade_load_transfer: bool = False):
        self.vehicle = vehicle
        self.lasers = lasers
        self.sim = sim.ideal() if ideal else sim
        self.road = road
        self.speed = speed
        self.rate_hz = float(sensors["rate_hz"])
        self.speed_rate_hz = float(sensors["speed_rate_hz"])
        self.speed_latency_s = float(sensors["speed_latency_s"])
        period = 1.0 / self.rate_hz
        self.decimation = max(1, int(round(period / self.sim.substep_s)))
        self.substep_s = period / self.decimation
        # grade_load_transfer: a grade's load transfer, which the textbook half-car leaves out
        # (cpp/plant/half_car_dynamics.hpp).
        self.dyn = _plant.HalfCarSimulator(vehicle, self.substep_s, bool(self.sim.tyre_lift_off),
                                           grade_load_transfer)
        self.l_f = vehicle["cg_to_front_axle_m"]
        self.wb = vehicle["wheelbase_m"]
        self.l_r = self.wb - self.l_f
        self.h_cg = vehicle["cg_height_m"]
        self.mass = vehicle["body_mass_kg"]
        self.sample = 0  # index of the next sensor sample
        rng = np.random.default_rng(seed)
        s = self.sim
        acc = dict(noise_density=s.accel_noise_density_mps2_per_rthz, bias_std=s.accel_bias_std_mps2,
                   drift_per_rts=s.accel_bias_drift_mps2_per_rts, quantisation=s.accel_quantisation_mps2)
        self.imu_accel = NoisyChannel(rng, self.rate_hz, (3,), **acc)
        self.imu_pitch_rad = np.deg2rad(s.imu_pitch_misalignment_deg)
        self.imu_gyro = NoisyChannel(rng, self.rate_hz, (3,), noise_density=s.gyro_noise_density_radps_per_rthz,
                                     bias_std=s.gyro_bias_std_radps, drift_per_rts=s.gyro_bias_drift_radps_per_rts,
                                     quantisation=s.gyro_quantisation_radps)
        self.corner_body = NoisyChannel(rng, self.rate_hz, (4,), **acc)
        self.corner_wheel = NoisyChannel(rng, self.rate_hz, (4,), **acc)
        self.laser_noise = [NoisyChannel(rng, self.rate_hz, (), noise_std=s.laser_noise_std_m,
                                         quantisation=s.laser_quantisation_m) for _ in lasers]
        self.laser_drop = [Dropouts(rng, s.laser_dropout_probability, s.laser_dropout_mean_samples) for _ in lasers]
        self.speed_noise = NoisyChannel(rng, self.speed_rate_hz, (), noise_std=s.speed_noise_std_mps)
        self.speed_drop = Dropouts(rng, s.speed_dropout_probability)

    def _inputs(self, t):
        s = self.speed.distance_m(t)
        v = self.speed.speed_mps(t)
        a = self.speed.accel_mps2(t)
        rear = s - self.wb
        u = np.empty((t.size, 5))
        u[:, 0] = self.road.height_m(s)
        u[:, 1] = self.road.slope(s) * v
        u[:, 2] = self.road.height_m(rear)
        u[:, 3] = self.road.slope(rear) * v
        u[:, 4] = -self.mass * a * self.h_cg  # braking (a < 0) pitches the nose down
        return u

    def next_chunk(self, n: int) -> dict:
        """The next n sensor samples: true motion, sensor readings and truth, as arrays."""
        d = self.decimation
        k0 = self.sample * d
        t_sub = (k0 + np.arange(n * d + 1)) * self.substep_s
        out = self.dyn.run(self._inputs(t_sub), d)
        x = out["state"][:-1]
        dx = out["state_derivative"][:-1]
        t = t_sub[::d][:-1]
        self.sample += n
        s = self.speed.distance_m(t)
        v = self.speed.speed_mps(t)
        a_x = self.speed.accel_mps2(t)
        z, th, q = x[:, 0], x[:, 1], x[:, 5]
        zdd, thdd = dx[:, 4], dx[:, 5]
        c = dict(t_s=t, front_axle_distance_m=s, speed_mps=v, accel_mps2=a_x, heave_m=z, pitch_rad=th,
                 front_in_contact=out["front_in_contact"][:-1], rear_in_contact=out["rear_in_contact"][:-1])
        # IMU at the CG: specific force (true acceleration minus gravity) in body axes.
        ct, st = np.cos(th), np.sin(th)
        f_x = a_x * ct - (zdd + GRAVITY_MPS2) * st
        f_z = a_x * st + (zdd + GRAVITY_MPS2) * ct
        # The IMU's own axes, pitched by its misalignment against the body's.
        cm, sm = np.cos(self.imu_pitch_rad), np.sin(self.imu_pitch_rad)
        accel = np.stack([f_x * cm - f_z * sm, np.zeros(n), f_x * sm + f_z * cm], axis=1)
        gyro = np.stack([np.zeros(n), q, np.zeros(n)], axis=1)
        c["imu_accel_mps2"] = self.imu_accel.apply(accel)
        c["imu_gyro_radps"] = self.imu_gyro.apply(gyro)
        # Corner body accelerometers (above the axles, at CG height): f_z - theta'' bx - theta'^2 bz.
        f_front = f_z - thdd * self.l_f
        f_rear = f_z + thdd * self.l_r
        c["corner_body_mps2"] = self.corner_body.apply(np.stack([f_front, f_front, f_rear, f_rear], axis=1))
        wf, wr = dx[:, 6] + GRAVITY_MPS2, dx[:, 7] + GRAVITY_MPS2
        c["corner_wheel_mps2"] = self.corner_wheel.apply(np.stack([wf, wf, wr, wr], axis=1))
        # Lasers: exact beam geometry.
        x_cg, z_cg = s - self.l_f, self.h_cg + z
        c["lasers"] = []
        for i, g in enumerate(self.lasers):
            bx = self.l_f + g.ahead_of_front_axle_m
            bz = g.mount_height_m - self.h_cg
            mx = x_cg + bx * ct + bz * st
            mz = z_cg - bx * st + bz * ct
            beam = np.radians(g.beam_angle_from_vertical_deg) - th
            r, foot = beam_footprints(self.road, mx, mz, beam)
            meas = self.laser_noise[i].apply(r)
            valid = (meas >= g.range_min_m) & (meas <= g.range_max_m) & ~self.laser_drop[i].mask(n)
            c["lasers"].append(dict(distance_m=np.where(valid, meas, 0.0), valid=valid, true_distance_m=r,
                                    footprint_distance_m=foot, road_height_m=self.road.height_m(foot)))
        # GPS speed at its own rate, sampled at its instants within this chunk.
        period_us = int(round(1e6 / self.speed_rate_hz))
        t0_us, t1_us = int(round(t[0] * 1e6)), int(round((t[-1] + 1.0 / self.rate_hz) * 1e6))
        first = -(-t0_us // period_us) * period_us
        ts = np.arange(first, t1_us, period_us) / 1e6
        sp = self.speed_noise.apply(self.speed.speed_mps(ts))
        sp_valid = ~self.speed_drop.mask(ts.size)
        c["speed_t_s"] = ts
        c["speed_meas_mps"] = np.where(sp_valid, np.maximum(sp, 0.0), 0.0)
        c["speed_valid"] = sp_valid
        return c

    def static_laser_distance_m(self, g: LaserGeometry) -> float:
        """Reading on a flat road at rest: h / cos(alpha)."""
        return g.mount_height_m / np.cos(np.radians(g.beam_angle_from_vertical_deg))
