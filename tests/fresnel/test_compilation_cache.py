"""``fresnel.enable_compilation_cache``: XLA's executables in shadefit's cache folder,
unless the caller already gave JAX a folder, which is kept (JAX opens its cache once, and
the folder's path is part of every key: moving it made every later compilation miss).
Each case runs in a fresh interpreter, whose JAX starts as a user's would."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

#: Prints what the function returned, the environment variable and (when JAX was
#: imported) the folder JAX's configuration names, after ``setup`` ran.
PROBE = """
import json, os, sys
{setup}
from shadefit.fresnel import enable_compilation_cache
returned = enable_compilation_cache()
config = None
if "jax" in sys.modules:
    import jax
    config = jax.config.jax_compilation_cache_dir
print(json.dumps([returned, os.environ.get("JAX_COMPILATION_CACHE_DIR"), config]))
"""


def _probe(tmp_path: Path, setup: str, environment: dict[str, str]) -> list[str | None]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("JAX_")}
    env.update(SHADEFIT_CACHE_DIR=str(tmp_path / "cache"), **environment)
    done = subprocess.run(
        [sys.executable, "-c", PROBE.format(setup=setup)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=True,
    )
    return list(json.loads(done.stdout))


@pytest.mark.parametrize(
    ("setup", "environment", "expected"),
    [
        # the command line: before JAX starts, nothing chosen -> shadefit's folder
        ("", {}, ["{cache}/xla", "{cache}/xla", None]),
        # a folder in JAX's environment variable is kept
        ("", {"JAX_COMPILATION_CACHE_DIR": "{mine}"}, ["{mine}", "{mine}", None]),
        # JAX already imported, nothing chosen -> shadefit's folder, in its configuration
        ("import jax", {}, ["{cache}/xla", None, "{cache}/xla"]),
        # JAX configured by the caller -> kept
        (
            "import jax; jax.config.update('jax_compilation_cache_dir', {mine!r})",
            {},
            ["{mine}", None, "{mine}"],
        ),
    ],
    ids=["fresh", "environment", "imported", "configured"],
)
def test_a_folder_the_caller_chose_is_kept(
    tmp_path: Path, setup: str, environment: dict[str, str], expected: list[str | None]
) -> None:
    names = {"cache": str(tmp_path / "cache"), "mine": str(tmp_path / "mine")}
    setup = setup.format(**names)
    environment = {k: v.format(**names) for k, v in environment.items()}
    wanted = [None if e is None else e.format(**names) for e in expected]
    assert _probe(tmp_path, setup, environment) == wanted
