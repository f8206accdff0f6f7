"""Shared test configuration: float64 available, fixed seeds, an isolated cache."""

from __future__ import annotations

import jax
import pytest

# Tests compare against float64 references; float32 paths pass float32 inputs explicitly.
jax.config.update("jax_enable_x64", True)

#: Seed of every random sample in the suite.
SEED = 20261214


@pytest.fixture(scope="session", autouse=True)
def _isolated_cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Extraction cache in a temporary folder, so tests never touch the user's cache."""
    import os

    os.environ["SHADEFIT_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
