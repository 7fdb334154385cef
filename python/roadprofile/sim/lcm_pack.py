"""Vectorised LCM encoding of whole arrays of plant messages.

LCM's wire format is big-endian and packed: the type's 8-byte fingerprint, then each field in
declaration order (strings as int32 length including the NUL, the bytes, the NUL; nested structs
without their own fingerprint). For fixed-size messages that is one numpy structured dtype, so a
chunk of 10,000 messages encodes in one call instead of 10,000 lcm-gen encode() calls. The tests
check every packer byte-for-byte against the lcm-gen classes.
"""

from __future__ import annotations

import numpy as np

import roadprofile


def _fp(cls) -> np.int64:
    return np.frombuffer(cls._get_packed_fingerprint(), dtype=">i8")[0]


def _string_fields(name: str, text: str):
    raw = text.encode("utf-8")
    return [(f"{name}_len", ">i4"), (name, f"S{len(raw) + 1}")], len(raw) + 1


def _split(arr: np.ndarray) -> list[bytes]:
    buf = arr.tobytes()
    size = arr.dtype.itemsize
    return [buf[i:i + size] for i in range(0, len(buf), size)]


def pack_laser(utime, sensor_id: str, distance_m, valid) -> list[bytes]:
    sfields, slen = _string_fields("sensor_id", sensor_id)
    dt = np.dtype([("fp", ">i8"), ("utime", ">i8")] + sfields + [("distance_m", ">f8"), ("valid", "i1")])
    a = np.zeros(len(utime), dt)
    a["fp"] = _fp(roadprofile.laser_height_t)
    a["utime"] = utime
    a["sensor_id_len"] = slen
    a["sensor_id"] = sensor_id.encode()
    a["distance_m"] = distance_m
    a["valid"] = valid
    return _split(a)


def pack_imu(utime, accel_mps2, gyro_radps) -> list[bytes]:
    dt = np.dtype([("fp", ">i8"), ("utime", ">i8"), ("accel", ">f8", (3,)), ("gyro", ">f8", (3,))])
    a = np.zeros(len(utime), dt)
    a["fp"] = _fp(roadprofile.imu_t)
    a["utime"] = utime
    a["accel"] = accel_mps2
    a["gyro"] = gyro_radps
    return _split(a)


def pack_corner(utime, body_mps2, wheel_mps2) -> list[bytes]:
    dt = np.dtype([("fp", ">i8"), ("utime", ">i8"), ("body", ">f8", (4,)), ("wheel", ">f8", (4,))])
    a = np.zeros(len(utime), dt)
    a["fp"] = _fp(roadprofile.corner_accel_t)
    a["utime"] = utime
    a["body"] = body_mps2
    a["wheel"] = wheel_mps2
    return _split(a)


def pack_speed(utime, speed_mps, valid) -> list[bytes]:
    dt = np.dtype([("fp", ">i8"), ("utime", ">i8"), ("speed", ">f8"), ("valid", "i1")])
    a = np.zeros(len(utime), dt)
    a["fp"] = _fp(roadprofile.vehicle_speed_t)
    a["utime"] = utime
    a["speed"] = speed_mps
    a["valid"] = valid
    return _split(a)


def pack_truth(utime, front_axle_distance_m, speed_mps, heave_m, pitch_rad, lasers) -> list[bytes]:
    """lasers: list of (sensor_id, footprint_distance_m array, road_height_m array)."""
    fields = [("fp", ">i8"), ("utime", ">i8"), ("front_axle_distance_m", ">f8"), ("speed_mps", ">f8"),
              ("body_heave_m", ">f8"), ("body_pitch_rad", ">f8"), ("num_lasers", ">i4")]
    lens = []
    for i, (sid, _, _) in enumerate(lasers):
        sf, slen = _string_fields(f"id{i}", sid)
        fields += sf + [(f"foot{i}", ">f8"), (f"road{i}", ">f8")]
        lens.append(slen)
    a = np.zeros(len(utime), np.dtype(fields))
    a["fp"] = _fp(roadprofile.sim_truth_t)
    a["utime"] = utime
    a["front_axle_distance_m"] = front_axle_distance_m
    a["speed_mps"] = speed_mps
    a["body_heave_m"] = heave_m
    a["body_pitch_rad"] = pitch_rad
    a["num_lasers"] = len(lasers)
    for i, (sid, foot, road) in enumerate(lasers):
        a[f"id{i}_len"] = lens[i]
        a[f"id{i}"] = sid.encode()
        a[f"foot{i}"] = foot
        a[f"road{i}"] = road
    return _split(a)
