"""Where shadefit keeps what it can compute again (extracted datasets, SPIR-V costs, XLA
executables): ``$SHADEFIT_CACHE_DIR``, else ``$XDG_CACHE_HOME/shadefit``, else
``~/.cache/shadefit``. Deleting it costs time, never a result."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_directory"]


def cache_directory(part: str = "") -> Path:
    """The cache folder, or its sub-folder ``part`` (not created here)."""
    if explicit := os.environ.get("SHADEFIT_CACHE_DIR"):
        root = Path(explicit)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        root = Path(base) / "shadefit"
    return root / part if part else root
