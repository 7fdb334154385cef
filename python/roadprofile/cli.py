"""The `roadprofile` command: one entry point, one subcommand per test-day job."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from roadprofile.cli_common import OneLineParser
    parser = OneLineParser(
        prog="roadprofile",
        description="Road profile from laser height sensors: simulated plant, plots, spy, roughness.",
    )
    from roadprofile.cli_common import add_version
    add_version(parser, "roadprofile")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    from roadprofile import calib_plot, demo, export, plot_cli, report, roughness, sim_cli, spy
    sim_cli.add_parser(sub)
    plot_cli.add_parser(sub)
    calib_plot.add_parser(sub)
    spy.add_parser(sub)
    demo.add_parser(sub)
    roughness.add_parser(sub)
    export.add_parser(sub)
    report.add_parser(sub)
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    from roadprofile.lcm_util import MissingProgram
    from roadprofile.outputs import OutputError
    try:
        return args.run(args)
    except (OutputError, MissingProgram) as exc:
        # An output that cannot be written, a program not installed: one line, no traceback,
        # nothing half-written.
        print(f"roadprofile {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
