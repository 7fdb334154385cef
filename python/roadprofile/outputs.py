"""Outputs that are complete or absent.

Every file a tool writes goes to a temporary file beside its final name and is renamed over it
only when the tool has written all of it (and synced it): a failed run (a bad config found late, a
full disk, Ctrl-C) leaves an older file as it was and no partial file under the final name. The
C++ tools do the same (cpp/estimator/output_file.hpp).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator


class OutputError(OSError):
    """An output that cannot be written: str() is one line naming the file and the reason."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yields a temporary path in path's folder; on a clean exit from the block it is synced and
    renamed to path, on an exception removed (and the exception goes on)."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a folder")
    if path.exists() and not path.is_file():
        # A device, a pipe or a socket (/dev/null, a FIFO): written in place. A temporary file
        # renamed over it would replace the device node with a regular file.
        if not os.access(path, os.W_OK):
            raise OutputError(f"cannot write {path}: permission denied")
        yield path
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=str(path.parent))
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        os.chmod(tmp_path, 0o666 & ~_umask())
        yield tmp_path
        try:
            with open(tmp_path, "rb") as f:
                os.fsync(f.fileno())
            os.replace(tmp_path, path)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_output(path: str | os.PathLike, data: str | bytes) -> None:
    """Writes a whole file through atomic_output; OutputError (one line) on failure."""
    with atomic_output(path) as tmp:
        try:
            if isinstance(data, bytes):
                tmp.write_bytes(data)
            else:
                tmp.write_text(data)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """fig.savefig through atomic_output (the format from path's suffix); returns path."""
    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"
    with atomic_output(path) as tmp:
        try:
            fig.savefig(tmp, format=fmt, **kwargs)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path


def output_folder(path: str | os.PathLike) -> Path:
    """Makes a tool's output folder (and its parents); OutputError (one line) if it cannot."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot make the output folder {path}: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into {path}: permission denied")
    return path
