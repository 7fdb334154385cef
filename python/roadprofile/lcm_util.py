"""LCM helpers shared by the tools: bus URLs, decoding by fingerprint, the real LCM binaries."""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

import roadprofile

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"


class DecodeError(ValueError):
    """Bytes that are not a roadprofile message (unknown fingerprint, truncated or corrupt)."""


def message_classes() -> dict[bytes, type]:
    """Packed fingerprint -> message class, for every roadprofile type."""
    out = {}
    for name in roadprofile.MESSAGE_TYPES:
        cls = getattr(roadprofile, name)
        out[cls._get_packed_fingerprint()] = cls
    return out


_CLASSES: dict[bytes, type] | None = None


def decode_any(data: bytes):
    """Decode bytes as whichever roadprofile type their fingerprint names.

    Raises DecodeError with the reason when the bytes are too short, of an unknown type, or
    truncated/corrupt.
    """
    global _CLASSES
    if _CLASSES is None:
        _CLASSES = message_classes()
    if len(data) < 8:
        raise DecodeError(f"{len(data)} bytes: too short for an LCM message (8-byte fingerprint)")
    cls = _CLASSES.get(bytes(data[:8]))
    if cls is None:
        raise DecodeError(f"unknown fingerprint {bytes(data[:8]).hex()}: not a roadprofile message")
    try:
        return cls.decode(data)
    except Exception as exc:  # lcm-gen raises ValueError or struct.error
        raise DecodeError(f"{cls.__name__}: truncated or corrupt ({len(data)} bytes): {exc}") from exc


LCM_PROVIDERS = ("udpm", "mpudpm", "file", "memq", "tcpq")


def bus_url(arg: str | None, config_url: str) -> str:
    """The LCM URL a tool uses, as LCM's own tools choose it: --lcm-url, else $LCM_DEFAULT_URL,
    else the config's estimator.lcm_url. ValueError (one line) for a provider LCM does not have."""
    url = arg or os.environ.get("LCM_DEFAULT_URL") or config_url
    provider = url.split("://", 1)[0] if "://" in url else ""
    if provider not in LCM_PROVIDERS:
        raise ValueError(f"cannot use LCM URL '{url}': its provider must be one of {', '.join(LCM_PROVIDERS)} "
                         "(e.g. udpm://239.255.76.67:7667?ttl=0)")
    return url


def isolated_url(port: int | None = None) -> str:
    """A udpm URL on loopback (ttl=0) with its own port, so tests and demos do not hear others."""
    if port is None:
        port = random.randint(20000, 60000)
    return f"udpm://239.255.76.67:{port}?ttl=0"


def lcm_site_dir() -> Path:
    """The folder that holds LCM's wheel: the lcm module and its bin/, lib/ and share/java/. In a
    venv that is site-packages; installed (cmake --install), <prefix>/lib/roadprofile/site."""
    import lcm
    return Path(lcm.__file__).resolve().parents[1]


class MissingProgram(FileNotFoundError):
    """A program of the LCM wheel or of the build is not where it should be (one line)."""


def real_lcm_binary(name: str) -> str:
    """Path of the real lcm-logger / lcm-logplayer / lcm-spy program shipped in the lcm wheel.

    The commands of the same name on the venv's PATH are Python wrappers that start the real
    program as a child; SIGTERM to the wrapper leaves the child running, so supervisors use these.
    """
    p = lcm_site_dir() / "bin" / name
    if not p.exists():
        raise MissingProgram(f"{p} not found: is the lcm wheel installed in this environment? "
                             "(./tools/bootstrap installs it into .venv)")
    return str(p)


def lcm_jar() -> str:
    return str(lcm_site_dir() / "share" / "java" / "lcm.jar")


def repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


def build_dir() -> Path:
    return Path(os.environ.get("RP_BUILD", repo_root() / "build"))


def installed_prefix() -> Path | None:
    """The install prefix when this package runs installed (<prefix>/lib/roadprofile/site/roadprofile),
    else None (a checkout)."""
    here = Path(__file__).resolve().parent
    prefix = here.parents[3]
    if here.parent.name == "site" and (prefix / "share" / "roadprofile").is_dir():
        return prefix
    return None


def binary(name: str) -> str:
    """Path of one of the project's executables: build/bin of a checkout, or <prefix>/bin installed."""
    p = build_dir() / "bin" / name
    prefix = installed_prefix()
    if not p.exists() and prefix is not None and (prefix / "bin" / name).exists():
        p = prefix / "bin" / name
    if not p.exists():
        sys.exit(f"roadprofile: {p} not found: build first (./tools/test or ./tools/demo build everything)")
    return str(p)


def types_jar() -> str:
    prefix = installed_prefix()
    if prefix is not None:
        return str(prefix / "share" / "java" / "roadprofile_lcmtypes.jar")
    return str(build_dir() / "java" / "roadprofile_lcmtypes.jar")


def lcm_env() -> dict:
    """Environment for child processes that link liblcm from the wheel."""
    env = dict(os.environ)
    lib = str(lcm_site_dir() / "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    return env
