"""Scenarios (a road and a speed profile) from command-line style options, shared by the CLI,
the tests and the benchmarks, so `--road bump --speed-kph 30` means the same everywhere."""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from roadprofile.sim.roads import Bump, CsvRoad, FlatRoad, IsoRandomRoad, Road, RoadSum
from roadprofile.sim.speed_profile import SpeedProfile

KPH = 1.0 / 3.6


@dataclass
class Scenario:
    road: Road
    speed: SpeedProfile
    duration_s: float
    description: str


def add_scenario_arguments(p: argparse.ArgumentParser):
    g = p.add_argument_group("scenario")
    g.add_argument("--road", default="bump", metavar="SPEC",
                   help="road features joined by '+': flat, bump, hill (a long raised cosine: a grade "
                        "that pitches the whole car), iso-A..iso-E (ISO 8608 random road), "
                        "csv:FILE (distance_m,height_m). Default: bump")
    g.add_argument("--bump-at-m", type=float, default=30.0, help="bump start along the path (default 30 m)")
    g.add_argument("--bump-height-m", type=float, default=0.050, help="bump height H (default 0.050, paper eq. 5)")
    g.add_argument("--bump-length-m", type=float, default=0.350, help="bump length L (default 0.350, paper eq. 5)")
    g.add_argument("--hill-at-m", type=float, default=100.0, help="hill start along the path (default 100 m)")
    g.add_argument("--hill-height-m", type=float, default=2.0, help="hill height (default 2 m)")
    g.add_argument("--hill-length-m", type=float, default=100.0,
                   help="hill length (default 100 m: the steepest grade is pi * height / length, 6.3 %%)")
    g.add_argument("--road-length-m", type=float, default=500.0, help="length of a random road (default 500 m)")
    g.add_argument("--road-start-m", type=float, default=10.0, help="where a random road starts (default 10 m)")
    g.add_argument("--speed-kph", type=float, default=30.0, help="(start) speed (default 30 km/h)")
    g.add_argument("--brake-mps2", type=float, help="brake at this deceleration from --brake-at-s")
    g.add_argument("--accel-mps2", type=float, help="accelerate at this rate from --brake-at-s")
    g.add_argument("--brake-at-s", type=float, default=None, help="when braking/accelerating starts (s)")
    g.add_argument("--to-kph", type=float, default=None, help="speed at the end of braking/accelerating")
    g.add_argument("--stand-s", type=float, default=None,
                   help="stop and go: brake (--brake-mps2) to a stop, stand this long, accelerate "
                        "(--accel-mps2) back to --speed-kph")
    g.add_argument("--speed-csv", metavar="FILE", help="speed profile CSV with columns time_s,speed_mps")
    g.add_argument("--duration-s", type=float, help="how long to drive (default: to the end of the road)")
    g.add_argument("--seed", type=int, default=1, help="random seed of the road and the sensor noise (default 1)")


def make_road(spec: str, args) -> Road:
    parts = []
    for token in spec.split("+"):
        token = token.strip()
        if token == "flat":
            parts.append(FlatRoad())
        elif token == "bump":
            parts.append(Bump(args.bump_at_m, args.bump_height_m, args.bump_length_m))
        elif token == "hill":
            parts.append(Bump(args.hill_at_m, args.hill_height_m, args.hill_length_m))
        elif token.lower().startswith("iso-"):
            parts.append(IsoRandomRoad(token[4:], args.road_length_m, seed=args.seed + 1000,
                                       start_m=args.road_start_m))
        elif token.startswith("csv:"):
            parts.append(CsvRoad(token[4:]))
        else:
            raise ValueError(f"--road: unknown feature {token!r} (use flat, bump, hill, iso-A..iso-E or csv:FILE)")
    return parts[0] if len(parts) == 1 else RoadSum(parts)


def make_speed(args) -> SpeedProfile:
    v0 = args.speed_kph * KPH
    if args.speed_csv:
        return SpeedProfile.from_csv(args.speed_csv)
    if args.stand_s is not None:
        if args.brake_mps2 is None or args.accel_mps2 is None:
            raise ValueError("--stand-s needs --brake-mps2 and --accel-mps2")
        at = args.brake_at_s if args.brake_at_s is not None else 2.0
        return SpeedProfile.stop_and_go(v0, args.brake_mps2, at, args.stand_s, args.accel_mps2)
    if args.brake_mps2 is not None:
        at = args.brake_at_s if args.brake_at_s is not None else 2.0
        return SpeedProfile.braking(v0, args.brake_mps2, at, (args.to_kph or 0.0) * KPH)
    if args.accel_mps2 is not None:
        if args.to_kph is None:
            raise ValueError("--accel-mps2 needs --to-kph")
        at = args.brake_at_s if args.brake_at_s is not None else 2.0
        return SpeedProfile.accelerating(v0, args.accel_mps2, at, args.to_kph * KPH)
    if v0 < 0:
        raise ValueError("--speed-kph must be >= 0")
    return SpeedProfile.constant(v0)


def default_duration_s(road: Road, speed: SpeedProfile, args) -> float:
    """Drive until the rear axle is 15 m past the last feature, or 3 s after the car stops."""
    if np.isfinite(road.length_m):
        end_m = road.length_m
    elif "bump" in args.road or "hill" in args.road:
        ends = [args.bump_at_m + args.bump_length_m] if "bump" in args.road else []
        ends += [args.hill_at_m + args.hill_length_m] if "hill" in args.road else []
        end_m = max(ends)
    else:
        end_m = 300.0
    target = end_m + 15.0 + 2.703
    t_end = speed.end_time_s()
    if speed.v[-1] <= 0.0:
        return t_end + 3.0 if speed.distance_m(t_end) < target else _time_to(speed, target)
    return _time_to(speed, target)


def _time_to(speed: SpeedProfile, distance_m: float) -> float:
    t_end = speed.end_time_s()
    if speed.distance_m(t_end) >= distance_m:
        ts = np.linspace(0.0, t_end, 20001)
        return float(ts[np.searchsorted(speed.distance_m(ts), distance_m)])
    return t_end + (distance_m - speed.distance_m(t_end)) / max(speed.v[-1], 1e-9)


def make_scenario(args) -> Scenario:
    road = make_road(args.road, args)
    speed = make_speed(args)
    duration = args.duration_s if args.duration_s is not None else default_duration_s(road, speed, args)
    desc = f"road {args.road}, {args.speed_kph:g} km/h"
    if args.brake_mps2:
        desc += f", braking {args.brake_mps2:g} m/s^2"
    return Scenario(road, speed, float(duration), desc)
