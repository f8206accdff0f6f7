"""The Metal checks' precompiled prelude (``msl-pch`` in the cache folder): built once
and read by every later build; a cache folder that cannot hold it, or a precompiled
header g++ cannot use, costs time and never a result."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shadefit import glrun
from shadefit.data.cache import AREAS, cache_directory
from shadefit.glrun import _targets

from ..conftest import require_tool

CALL = "float4(a.x * 2.0f, a.y + 1.0f, 0.0f, 1.0f)"


def _run(x: np.ndarray) -> np.ndarray:
    return glrun.run_samples("msl", "", CALL, [x], name="prelude")


def _expected(x: np.ndarray) -> np.ndarray:
    x32 = x.astype(np.float32)
    return np.stack([x32[:, 0] * 2, x32[:, 1] + 1, 0 * x32[:, 0], 1 + 0 * x32[:, 0]], 1)


@pytest.fixture
def fresh(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty cache folder of this test's own (nothing memoised: every call builds)."""
    require_tool("g++", "g++")
    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(_targets, "_PRELUDES", {})
    return tmp_path / "cache"


def test_the_prelude_is_built_once_and_read_by_every_build(fresh: Path) -> None:
    assert "msl-pch" in dict(AREAS)  # shadefit cache --info and --clear know it
    x = np.random.default_rng(1).uniform(-1, 1, (40, 3))
    np.testing.assert_array_equal(_run(x), _expected(x))
    (built,) = cache_directory("msl-pch").glob(f"*/{_targets.PRELUDE_HEADER}.gch")
    stamp = built.stat().st_mtime_ns
    _targets._PRELUDES.clear()  # as a new process
    np.testing.assert_array_equal(_run(x + 1), _expected(x + 1))
    assert built.stat().st_mtime_ns == stamp
    assert not list(cache_directory("msl-pch").glob(".building-*"))


def test_a_precompiled_header_g_plus_plus_cannot_use_is_ignored(fresh: Path) -> None:
    x = np.random.default_rng(2).uniform(-1, 1, (8, 3))
    _run(x)
    (built,) = cache_directory("msl-pch").glob(f"*/{_targets.PRELUDE_HEADER}.gch")
    built.write_bytes(b"not a precompiled header")
    _targets._PRELUDES.clear()
    np.testing.assert_array_equal(_run(x + 2), _expected(x + 2))


def test_a_cache_folder_that_cannot_hold_it_only_costs_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    require_tool("g++", "g++")
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("SHADEFIT_CACHE_DIR", str(blocker))
    monkeypatch.setattr(_targets, "_PRELUDES", {})
    x = np.random.default_rng(3).uniform(-1, 1, (8, 3))
    np.testing.assert_array_equal(_run(x), _expected(x))
    folder = _targets._PRELUDES[glrun.target_tools("msl")[0]]
    assert (folder / _targets.PRELUDE_HEADER).is_file()
    assert not (folder / f"{_targets.PRELUDE_HEADER}.gch").exists()


def test_the_library_is_compiled_with_internal_linkage(fresh: Path) -> None:
    """The library goes into an unnamed namespace ahead of the wrapper (g++ then compiles
    only what the call reaches), and its functions and constants stay the call's to use:
    a library with an unused function and a constant gives the call's values."""
    library = (
        "#include <metal_stdlib>\nusing namespace metal;\n"
        "constant float SF_SCALE = 2.0f;\n"
        "float sf_twice(float v) { return SF_SCALE * v; }\n"
        "float sf_unused(float v) { return v * v; }\n"
    )
    source = _targets._msl_samples(library, "float4(sf_twice(a.x), 0.0f, 0.0f, 1.0f)", 4, 1, {}, {})
    start, end = source.index("namespace {"), source.index("}  // namespace")
    assert start < source.index(library) < end < source.index("int main(")
    x = np.linspace(0.0, 1.0, 12).reshape(4, 3)
    out = glrun.run_samples("msl", library, "float4(sf_twice(a.x), 0.0f, 0.0f, 1.0f)", [x])
    np.testing.assert_array_equal(out[:, 0], 2 * x[:, 0].astype(np.float32))
