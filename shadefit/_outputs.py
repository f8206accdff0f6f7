"""The files a command writes (``--out``, ``--junit``): every path checked before the
work, and a command's files written all or none.

- ``-`` is standard output.
- A symbolic link is written through: the file it names is replaced, the link stays.
- A FIFO, a character device (``/dev/stdout``) or a socket is written to as a stream:
  nothing is renamed over it.
- A regular file (new or existing) is written atomically: a temporary file beside it,
  then ``os.replace``. An existing file is replaced only if shadefit wrote it (every
  file shadefit writes names itself near its start: a provenance header or comment,
  ``shadefit_version``, PNG metadata), is empty, or ``--replace`` is given; anything
  else is refused before the work, so ``--out README.md`` loses nothing.
  When a command has several outputs, all temporaries are written
  first and renamed last, so a failure leaves every earlier file as it was.
- A folder, a path whose parent is not a folder, or a parent that cannot be written is
  refused before the work (:class:`OutputError`, exit 2), naming the path the user gave.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from shadefit.fresnel import UserError

__all__ = ["Output", "OutputError", "write_outputs", "written_by_shadefit"]


class OutputError(UserError):
    """An output path shadefit will not write (exit 2, before any work)."""


#: How far into a file its "written by shadefit" mark is looked for.
MARK_BYTES = 1 << 16
MARK = b"shadefit"


def written_by_shadefit(path: Path) -> bool:
    """Whether the existing regular file ``path`` is empty or carries shadefit's mark."""
    try:
        with open(path, "rb") as handle:
            start = handle.read(MARK_BYTES)
    except OSError:
        return False
    return not start or MARK in start


@dataclass(frozen=True)
class Output:
    """A checked output path: where the user pointed and what is really written."""

    given: str  # as the user wrote it, for messages
    target: Path | None  # the regular file to replace; None for stdout or a stream
    stream: Path | None  # a FIFO or device to write to in place

    @classmethod
    def check(cls, given: str, option: str = "--out", replace: bool = False) -> Output:
        if given == "-":
            return cls(given, None, None)
        path = Path(given)
        if not path.name or given.endswith(("/", os.sep)):
            raise OutputError(f"{option} {given}: names a folder, not a file")
        real = Path(os.path.realpath(path))  # through every symbolic link
        try:
            mode = os.stat(real).st_mode
        except FileNotFoundError:
            mode = None
        except NotADirectoryError:
            above = next(p for p in real.parents if p.exists())
            raise OutputError(f"{option} {given}: {above} is not a folder") from None
        except OSError as error:
            raise OutputError(f"{option} {given}: cannot be checked ({error.strerror})") from None
        if mode is not None and stat.S_ISDIR(mode):
            raise OutputError(f"{option} {given}: is a folder; give a file's path")
        if mode is not None and (stat.S_ISFIFO(mode) or stat.S_ISCHR(mode) or stat.S_ISSOCK(mode)):
            if not os.access(real, os.W_OK):
                raise OutputError(f"{option} {given}: cannot be written")
            return cls(given, None, real)
        if mode is not None and not replace and not written_by_shadefit(real):
            raise OutputError(
                f"{option} {given}: exists and was not written by shadefit; give another "
                "path, or --replace to replace it"
            )
        parent = real.parent
        if parent.exists() and not parent.is_dir():
            raise OutputError(f"{option} {given}: {parent} is not a folder")
        existing = parent
        while not existing.exists():
            existing = existing.parent
        if not os.access(existing, os.W_OK | os.X_OK):
            raise OutputError(f"{option} {given}: cannot write into {existing}")
        return cls(given, real, None)


def write_outputs(outputs: Sequence[tuple[Output, str | bytes]]) -> None:
    """Write every output (see the module docstring): temporaries first, renames last."""
    staged: list[tuple[str, Path, Output]] = []
    current = "output"
    try:
        for output, content in outputs:
            current = output.given
            data = content.encode("utf-8") if isinstance(content, str) else content
            if output.target is None:
                continue
            output.target.parent.mkdir(parents=True, exist_ok=True)
            fd, temporary = tempfile.mkstemp(
                dir=output.target.parent, prefix=f".{output.target.name}.", suffix=".tmp"
            )
            staged.append((temporary, output.target, output))
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temporary, 0o666 & ~umask)  # mkstemp creates 0600: the usual mode
    except OSError as error:
        for temporary, _, _ in staged:
            Path(temporary).unlink(missing_ok=True)
        raise OutputError(f"{current}: cannot be written ({error.strerror})") from None
    except BaseException:
        for temporary, _, _ in staged:
            Path(temporary).unlink(missing_ok=True)
        raise
    for temporary, target, _ in staged:
        os.replace(temporary, target)
    for output, content in outputs:
        data = content.encode("utf-8") if isinstance(content, str) else content
        if output.target is not None:
            continue
        if output.stream is None:
            sys.stdout.flush()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        else:
            with open(output.stream, "wb") as handle:
                handle.write(data)
