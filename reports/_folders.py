"""The output folder of ``shadefit run``: checked before the work, replaced only when it is
shadefit's own, and swapped so that, at every instant, either the old folder or the new
one is there under its name.

Ownership: every folder a run writes holds :data:`MANIFEST`, the list of what it wrote.
A run replaces an existing folder only if it holds a manifest and nothing the manifest
does not list (so a file a user added is never deleted), unless asked to (``replace``).
Anything else (a user's folder, a file, a link, a device) is refused before any work.

The swap: a non-empty folder cannot be replaced by ``rename``; Linux swaps two paths in
one step with ``renameat2(RENAME_EXCHANGE)`` (Linux 3.15, most local file systems).
Where that is refused (another system, a file system without it), the old folder is
first renamed aside and the new one renamed in: a moment without the folder.

Staging folders are named ``.<name>.shadefit-staging-*`` and hold the writing process's
id; one left by a process that no longer runs (killed) is removed by the next run.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from shadefit.fresnel import UserError

__all__ = ["MANIFEST", "OutputFolderError", "Staging", "check_output_folder", "write_folder"]

#: The file that marks a folder as a shadefit run's, listing what it wrote.
MANIFEST = ".shadefit-run.json"
_STAGING = "shadefit-staging-"
_PID_FILE = ".pid"
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


class OutputFolderError(UserError):
    """An output folder shadefit will not write (exit 2, before any work)."""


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


#: What the first runs wrote, before the manifest: their results.json names the figures.
_FIRST_RUN_FILES = ("fresnel.glsl", "results.json", "summary.md", "report.html")


def _first_run_files(folder: Path) -> list[str] | None:
    """The files of a folder written by a run before manifests (results.json of schema
    ``shadefit.run/1`` lists its figures), or None."""
    try:
        document = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(document, dict) or document.get("schema") != "shadefit.run/1":
        return None
    figures = document.get("figures", [])
    if not isinstance(figures, list) or not all(isinstance(f, str) for f in figures):
        return None
    return [*_FIRST_RUN_FILES, *figures]


def _listed(folder: Path) -> set[str] | None:
    """The paths :data:`MANIFEST` of ``folder`` lists (with their folders), or None."""
    try:
        files = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        files = _first_run_files(folder)
        if files is None:
            return None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    listed = {MANIFEST}
    for name in files:
        parts = Path(name).parts
        listed.update("/".join(parts[: i + 1]) for i in range(len(parts)))
    return listed


def check_output_folder(folder: Path, replace: bool = False) -> Path:
    """The absolute output folder, after refusing what a run must not replace (see the
    module docstring); raises :class:`OutputFolderError` naming the path and why."""
    where = Path(os.path.abspath(folder))
    if where.is_symlink():
        raise OutputFolderError(
            f"{folder}: is a symbolic link; give the folder it points to "
            f"({os.path.realpath(folder)}) or another path"
        )
    if not where.exists():
        if where.parent.exists() and not where.parent.is_dir():
            raise OutputFolderError(f"{folder}: {where.parent} is not a folder")
        return where
    if not where.is_dir():
        raise OutputFolderError(f"{folder}: exists and is not a folder; give a folder's path")
    if replace:
        return where
    listed = _listed(where)
    if listed is None:
        if any(where.iterdir()):
            raise OutputFolderError(
                f"{folder}: exists and was not written by shadefit run (no {MANIFEST}); "
                "give a new or empty folder, or --replace to replace it whole"
            )
        return where
    foreign = sorted(
        str(p.relative_to(where))
        for p in where.rglob("*")
        if str(p.relative_to(where).as_posix()) not in listed
    )
    if foreign:
        shown = ", ".join(foreign[:5]) + (
            f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
        )
        raise OutputFolderError(
            f"{folder}: holds files shadefit did not write ({shown}); move them, or give "
            "--replace to replace the folder whole"
        )
    return where


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's: alive
        return True
    return True


def _remove_stale(folder: Path) -> None:
    """Remove staging folders of ``folder`` whose writing process is gone."""
    if not folder.parent.is_dir():
        return
    for candidate in folder.parent.glob(f".{folder.name}.{_STAGING}*"):
        try:
            pid = int((candidate / _PID_FILE).read_text(encoding="ascii"))
        except (OSError, ValueError):
            continue  # not one of ours, or still being set up
        if pid != os.getpid() and not _alive(pid):
            shutil.rmtree(candidate, ignore_errors=True)


def replace_folder(staging: Path, folder: Path) -> None:
    """Put the complete folder ``staging`` in the place of ``folder`` (a sibling), then
    delete the old one (see the module docstring)."""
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


@dataclass
class Staging:
    """A staging folder beside the output, made before the work (so that a folder that
    cannot be written fails at once) and committed or removed after it."""

    folder: Path
    path: Path

    @classmethod
    def open(cls, folder: Path) -> Staging:
        folder.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(folder)
        path = Path(tempfile.mkdtemp(prefix=f".{folder.name}.{_STAGING}", dir=folder.parent))
        try:
            (path / _PID_FILE).write_text(str(os.getpid()), encoding="ascii")
            return cls(folder, path)
        except BaseException:  # e.g. SIGTERM (shadefit.cli) just after the folder appeared
            shutil.rmtree(path, ignore_errors=True)
            raise

    def commit(self, files: dict[str, str | bytes], version: str) -> None:
        """Write ``files`` (path under the folder → content) and the manifest, then swap
        the staging folder in for the output; on any failure the output is as it was."""
        try:
            (self.path / _PID_FILE).unlink()
            manifest = {"writer": f"shadefit {version}", "files": sorted(files)}
            for name, content in {
                **files,
                MANIFEST: json.dumps(manifest, indent=1) + "\n",
            }.items():
                data = content if isinstance(content, bytes) else content.encode("utf-8")
                path = self.path / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            for path in [self.path, *(p for p in self.path.rglob("*") if p.is_dir())]:
                os.chmod(path, 0o755)
            replace_folder(self.path, self.folder)
        except BaseException:
            self.discard()
            raise

    def discard(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


def write_folder(folder: Path, files: dict[str, str | bytes], version: str = "") -> None:
    """Write ``files`` into a fresh staging folder and swap it in for ``folder``."""
    Staging.open(folder).commit(files, version)
