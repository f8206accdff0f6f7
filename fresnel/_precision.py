"""Scoped float64 for references and fits.

shadefit never flips ``jax_enable_x64`` globally at import time (that would change the
caller's JAX); the references and fits that need float64 run inside :func:`float64`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import jax

__all__ = ["float64"]


@contextlib.contextmanager
def float64() -> Iterator[None]:
    """Enable JAX's 64-bit mode for the duration of the ``with`` block only."""
    with jax.enable_x64(True):
        yield
