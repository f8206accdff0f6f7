"""Replacing an output folder so that, at every instant, either the old folder or the new
one is there under its name.

A non-empty folder cannot be replaced by ``rename``; Linux swaps two paths in one step
with ``renameat2(RENAME_EXCHANGE)`` (Linux 3.15, most local file systems). Where that is
refused (another system, a file system without it), the old folder is first renamed
aside and the new one renamed in: a moment without the folder, said in the docstring of
:func:`replace_folder`.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

__all__ = ["replace_folder", "write_folder"]

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` atomically; False where the system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    result = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    return result == 0


def replace_folder(staging: Path, folder: Path) -> None:
    """Put the complete folder ``staging`` in the place of ``folder`` (a sibling), then
    delete the old one. Atomic where the system swaps paths (Linux); elsewhere there is
    a moment between two renames without ``folder``."""
    if folder.exists():
        if _exchange(staging, folder):
            shutil.rmtree(staging)  # now the old folder
            return
        old = folder.with_name(f".{folder.name}.old")
        if old.exists():
            shutil.rmtree(old)
        folder.rename(old)
        staging.rename(folder)
        shutil.rmtree(old)
    else:
        staging.rename(folder)


def write_folder(folder: Path, files: dict[str, str | bytes]) -> None:
    """Write ``files`` (path under the folder → content) into a fresh sibling folder,
    then swap it in for ``folder``; on any failure ``folder`` is left as it was."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for name, content in files.items():
            data = content if isinstance(content, bytes) else content.encode("utf-8")
            path = staging / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        for path in [staging, *(p for p in staging.rglob("*") if p.is_dir())]:
            os.chmod(path, 0o755)
        replace_folder(staging, folder)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
