"""`roadprofile sim`: the simulated plant, live on LCM or straight into a log file."""

from __future__ import annotations

import sys
import time

from roadprofile.cli_common import HelpFormatter, add_config, add_moved, add_quiet, add_version

DEFAULT_START_UTIME = 1_700_000_000_000_000  # fixed for logs, so the same seed gives the same bytes


def add_parser(sub):
    from roadprofile.sim.scenario import add_scenario_arguments
    p = sub.add_parser(
        "sim", help="run the simulated half-car plant (live on LCM or into a log)",
        description="Simulated half-car (the reference paper's Table 1) driving over a road, publishing\n"
                    "LASER_1, LASER_2, IMU, CORNER_ACCEL, VEHICLE_SPEED and SIM_TRUTH as the real car does.\n\n"
                    "  roadprofile sim --road bump --speed-kph 30                  live, in real time\n"
                    "  roadprofile sim --road iso-C --speed-kph 50 -o c.lcmlog     a log, as fast as possible",
        formatter_class=HelpFormatter)
    add_version(p, "roadprofile sim")
    add_config(p)
    p.add_argument("-o", "--output", metavar="FILE", help="write an LCM log file instead of publishing on the bus")
    add_moved(p, "--log", "-o/--output (--log is for logs a tool reads)")
    p.add_argument("--lcm-url", help="LCM URL for live mode (default: $LCM_DEFAULT_URL, else estimator.lcm_url of the config)")
    p.add_argument("--speed", type=float, default=1.0, help="live mode: times faster than real time, as lcm-logplayer's --speed")
    add_moved(p, "--rate", "--speed")
    p.add_argument("--ideal", action="store_true", help="turn every sensor imperfection off")
    p.add_argument("--grade-load-transfer", action="store_true",
                   help="give the car a grade's load transfer, M g h_cg sin(grade) / wheelbase from the\n"
                        "front tyres to the rear: a real car squats by it on a climb; the textbook\n"
                        "half-car and the estimator's model leave it out (docs/kalman.md, open work 5)")
    p.add_argument("--start-utime", type=int, help="utime of the first sample (default: now live, fixed for logs)")
    add_quiet(p)
    add_scenario_arguments(p)
    p.set_defaults(run=run)
    return p


def build_plant(args, config=None):
    from roadprofile.config import Config
    from roadprofile.sim.plant import LaserGeometry, Plant
    from roadprofile.sim.scenario import make_scenario
    cfg = config or Config(args.config)
    scenario = make_scenario(args)
    keys = ("sensor_id", "channel", "ahead_of_front_axle_m", "mount_height_m", "beam_angle_from_vertical_deg",
            "range_min_m", "range_max_m")
    lasers = [LaserGeometry(**{k: l[k] for k in keys}) for l in cfg.lasers]
    plant = Plant(cfg.vehicle, lasers, cfg.sensors, cfg.simulation, scenario.road, scenario.speed,
                  seed=args.seed, ideal=args.ideal, grade_load_transfer=args.grade_load_transfer)
    return cfg, scenario, plant


def simulate(args, emit, start_utime: int, progress: bool) -> int:
    """Runs the whole scenario, handing each event to emit in arrival order; returns the count."""
    from roadprofile.sim.events import EventSink, chunk_events
    cfg, scenario, plant = build_plant(args)
    channels = dict(imu=cfg.sensors["imu_channel"], corner=cfg.sensors["corner_accel_channel"],
                    speed=cfg.sensors["speed_channel"], truth="SIM_TRUTH")
    n_total = int(round(scenario.duration_s * plant.rate_hz))
    chunk = int(plant.rate_hz)  # one second per chunk
    sink = EventSink(emit)
    done, next_report, t_start = 0, 0.1, time.monotonic()
    if progress:
        print(f"roadprofile sim: {scenario.description}, {scenario.duration_s:.1f} s of driving", file=sys.stderr)
    while done < n_total:
        n = min(chunk, n_total - done)
        c = plant.next_chunk(n)
        ev = chunk_events(c, start_utime, channels, plant.lasers, plant.speed_latency_s)
        chunk_end = start_utime + int(round(c["t_s"][-1] * 1e6))
        # Every later chunk's events arrive after this chunk's last sensor utime, so what has
        # arrived by then can be emitted; late speed messages wait in the sink.
        sink.push(ev, chunk_end)
        done += n
        if progress and done / n_total >= next_report:
            rate = done / plant.rate_hz / max(time.monotonic() - t_start, 1e-9)
            print(f"  {100 * done / n_total:5.1f} %  ({done / plant.rate_hz:.0f} s simulated, "
                  f"{rate:.0f}x real time)", file=sys.stderr)
            next_report += 0.1
    sink.flush()
    return n_total


def run(args) -> int:
    from roadprofile.outputs import atomic_output
    from roadprofile.sim.events import BusPublisher, LogWriter
    try:
        if args.output:
            start = args.start_utime if args.start_utime is not None else DEFAULT_START_UTIME
            t0 = time.monotonic()
            # The log appears under its name only when complete: a bad config, a full disk or
            # Ctrl-C leaves an older log there as it was.
            with atomic_output(args.output) as tmp:
                writer = LogWriter(str(tmp))
                try:
                    simulate(args, writer, start, progress=not args.quiet)
                finally:
                    writer.close()
            if not args.quiet:
                print(f"roadprofile sim: wrote {writer.count} events to {args.output} "
                      f"in {time.monotonic() - t0:.1f} s", file=sys.stderr)
            return 0
        from roadprofile.config import Config
        from roadprofile.lcm_util import bus_url
        url = bus_url(args.lcm_url, Config(args.config).estimator["lcm_url"])
        start = args.start_utime if args.start_utime is not None else int(time.time() * 1e6)
        pub = BusPublisher(url, args.speed, start)
        if not args.quiet:
            print(f"roadprofile sim: publishing on {url} at {args.speed:g}x real time (Ctrl-C stops)", file=sys.stderr)
        simulate(args, pub, start, progress=not args.quiet)
        return 0
    except KeyboardInterrupt:
        return 130
    except OSError as exc:
        # A write error names the file (OutputError) or carries it in its filename.
        where = f"{args.output}: " if args.output and not str(exc).startswith("cannot write") else ""
        print(f"roadprofile sim: error: {where}{exc.strerror if where and exc.strerror else exc}", file=sys.stderr)
        return 1
    except (ValueError, RuntimeError) as exc:
        print(f"roadprofile sim: error: {exc}", file=sys.stderr)
        return 2

