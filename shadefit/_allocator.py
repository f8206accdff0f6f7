"""The C allocator's settings for shadefit's own process (glibc only).

XLA's CPU runtime allocates each batch's temporaries (the exact references' batches hold
several arrays of 10–40 MB) from its worker threads. Under glibc's defaults those come
from per-thread arenas and, above the mmap threshold, from fresh mappings, which glibc
hands back to the kernel when they are freed: every batch then faults its pages in
again, zeroed by the kernel. On the copper ball's frame reference that was 4.3 million
page faults and 11–13 s of system time in a 15–19 s computation; with one arena, a
256 MiB mmap threshold and a 512 MiB trim threshold it is 0.28 million and 0.6 s, the
computation 8.2 s (its peak memory 0.6 → 1.2 GB). The default scene's cold run: 220 s →
182 s, system time 79 s → 13 s, 30 million page faults → 2 million, peak memory 2.3 →
2.7 GB (one ``/usr/bin/time`` each, 2-core x86_64). Set before any thread allocates (the
command line does it first); where the C library is not glibc nothing is changed.
"""

from __future__ import annotations

import ctypes
import ctypes.util

__all__ = ["ARENA_MAX", "MMAP_THRESHOLD", "TRIM_THRESHOLD", "tune_allocator"]

#: glibc's ``mallopt`` parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD, _M_ARENA_MAX = -1, -3, -8
#: One arena: the worker threads' temporaries come from the main heap, which keeps them.
ARENA_MAX = 1
#: Allocations below this come from the heap, not fresh mappings.
MMAP_THRESHOLD = 256 << 20
#: Free memory at the top of the heap up to this is kept, not returned to the kernel.
TRIM_THRESHOLD = 512 << 20


def tune_allocator() -> bool:
    """Apply :data:`ARENA_MAX`, :data:`MMAP_THRESHOLD` and :data:`TRIM_THRESHOLD` to this
    process's glibc allocator; whether they were applied (False on another C library,
    or where glibc refuses one)."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        libc.gnu_get_libc_version  # noqa: B018 - glibc only
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    done = [
        mallopt(_M_ARENA_MAX, ARENA_MAX),
        mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD),
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD),
    ]
    return all(r == 1 for r in done)
