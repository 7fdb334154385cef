"""What every `roadprofile` command line shares: one flag language (-o/--output for what a tool
writes, --log only for a log it reads, -c/--config, -q/--quiet, --duration-s, --version) and a
help formatter that states each default once."""

from __future__ import annotations

import argparse


def version() -> str:
    """The package's version (python/pyproject.toml; the C++ commands get it through CMake)."""
    from importlib.metadata import PackageNotFoundError, version as v
    try:
        return v("roadprofile")
    except PackageNotFoundError:
        from roadprofile import _core
        return _core.__version__


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's line breaks; adds "(default: X)" to an option's help only where
    the help does not say its default already and there is one worth saying."""

    def _get_help_string(self, action):
        h = action.help or ""
        d = action.default
        if ("default" in h.lower() or d is None or d is False or d is argparse.SUPPRESS or action.option_strings == []
                or isinstance(action, (argparse._HelpAction, argparse._VersionAction))):
            return h
        return f"{h} (default: %(default)s)" if h else "(default: %(default)s)"


class OneLineParser(argparse.ArgumentParser):
    """A usage error is one line (the usage is what --help is for), exit 2 as argparse's."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def add_version(p: argparse.ArgumentParser, prog: str) -> None:
    p.add_argument("--version", action="version", version=f"{prog} {version()}")


def add_config(p: argparse.ArgumentParser, what: str = "YAML config") -> None:
    p.add_argument("-c", "--config", metavar="FILE", help=f"{what} (default: config/paper_halfcar.yaml)")


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")


class _Moved(argparse.Action):
    """An old flag name: a one-line error that names the new one."""

    def __init__(self, option_strings, dest, new=None, **kw):
        self.new = new
        super().__init__(option_strings, dest, nargs="?", help=argparse.SUPPRESS, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} is now {self.new}")


def add_moved(p: argparse.ArgumentParser, old: str, new: str) -> None:
    p.add_argument(old, action=_Moved, new=new, dest="_moved_" + old.strip("-").replace("-", "_"))
