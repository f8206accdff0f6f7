"""Scoped float64 for references and fits.

shadefit never flips ``jax_enable_x64`` globally at import time (that would change the
caller's JAX); the references and fits that need float64 run inside :func:`float64`.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

from shadefit.data.cache import cache_directory

__all__ = ["enable_compilation_cache", "float64"]


@contextlib.contextmanager
def float64() -> Iterator[None]:
    """Enable JAX's 64-bit mode for the duration of the ``with`` block only."""
    import jax  # here, so that importing this module (and the CLI) stays light

    with jax.enable_x64(True):
        yield


def enable_compilation_cache() -> str:
    """Keep XLA's compiled executables under ``xla/`` of shadefit's cache folder
    (data.cache), every one of them (JAX's defaults skip compilations under a second,
    which is all of shadefit's), so a later process compiles nothing it compiled before.
    Called by the command line; library users opt in. Returns the folder in use.

    A folder the caller already gave JAX is kept (``jax_compilation_cache_dir`` set, or
    ``JAX_COMPILATION_CACHE_DIR`` in the environment): JAX opens its cache once, at its
    first compilation, and the folder's path is part of every executable's key (XLA's
    own caches under it are among the compile options), so moving it afterwards would
    only make every later compilation miss. Before JAX is imported this sets its
    environment variables (which JAX reads as it starts), so the command line validates
    its input without importing JAX."""
    folder = str(cache_directory("xla"))
    options: dict[str, str | float | int] = {
        "jax_compilation_cache_dir": folder,
        "jax_persistent_cache_min_compile_time_secs": 0.0,
        "jax_persistent_cache_min_entry_size_bytes": -1,
    }
    if "jax" in sys.modules:
        import jax

        chosen = getattr(jax.config, "jax_compilation_cache_dir", None)
        if chosen:
            return str(chosen)
        for name, value in options.items():
            jax.config.update(name, value)
        return folder
    chosen = os.environ.get("JAX_COMPILATION_CACHE_DIR")
    for name, value in options.items():
        os.environ.setdefault(name.upper(), str(value))
    return chosen or folder
