"""The cache folder's XLA areas keep a bound (shadefit.data.cache.trim_folder): over it,
the oldest files go first, down to half of it; the command trims its own folder, never
one its caller chose."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from shadefit.data.cache import trim_folder


def _entries(folder: Path, count: int, size: int = 100) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for age in range(count):  # entry-0 is the newest
        path = folder / f"entry-{age}"
        path.write_bytes(b"x" * size)
        os.utime(path, (1e9 - age, 1e9 - age))


def test_a_folder_over_its_bound_loses_its_oldest_entries_first(tmp_path: Path) -> None:
    _entries(tmp_path, 10)
    assert trim_folder(tmp_path, 1000) == 0  # at the bound: kept
    assert len(list(tmp_path.iterdir())) == 10
    assert trim_folder(tmp_path, 900) == 600  # over it: down to half the bound
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"entry-{a}" for a in range(4)]
    assert trim_folder(tmp_path / "absent", 10) == 0


def test_links_and_sub_folders_are_left_alone(tmp_path: Path) -> None:
    _entries(tmp_path / "xla", 4)
    outside = tmp_path / "precious"
    outside.write_bytes(b"y" * 1000)
    (tmp_path / "xla" / "link").symlink_to(outside)
    (tmp_path / "xla" / "sub").mkdir()
    trim_folder(tmp_path / "xla", 100)
    assert outside.read_bytes() == b"y" * 1000
    assert (tmp_path / "xla" / "link").is_symlink() and (tmp_path / "xla" / "sub").is_dir()


def _command(tmp_path: Path, **env: str) -> None:
    """``shadefit cache`` in a fresh interpreter whose XLA bound is 1000 bytes."""
    probe = (
        "import shadefit.data.cache as c; c.XLA_MAX_BYTES = 1000; "
        "from shadefit.cli import main; raise SystemExit(main(['cache']))"
    )
    clean = {k: v for k, v in os.environ.items() if not k.startswith("JAX_COMPILATION")}
    subprocess.run(
        [sys.executable, "-c", probe],
        env={**clean, "SHADEFIT_CACHE_DIR": str(tmp_path / "cache"), **env},
        check=True,
        capture_output=True,
        timeout=120,
    )


def test_a_command_trims_its_own_xla_folder_only(tmp_path: Path) -> None:
    own = tmp_path / "cache" / "xla"
    _entries(own, 20)
    _command(tmp_path)
    assert sorted(p.name for p in own.iterdir()) == [f"entry-{a}" for a in range(5)]
    chosen = tmp_path / "chosen"
    _entries(chosen, 20)
    _command(tmp_path, JAX_COMPILATION_CACHE_DIR=str(chosen))
    assert len(list(chosen.iterdir())) == 20
