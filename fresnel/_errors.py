"""Exceptions raised for bad user input (files, keys, ranges).

Every message names where the problem is (file and line or field, or the argument) and
what was expected, so that a user can fix the input without reading the code.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "DataError",
    "RangeError",
    "UnknownNameError",
    "UserError",
    "close_matches",
    "unknown_name",
]


class UserError(Exception):
    """Input that shadefit checked and refused: the user's to fix (the command line's
    exit status 2). Any other exception is a bug in shadefit."""


class DataError(UserError, ValueError):
    """A data file or registry entry is malformed; the message names file and field."""


class RangeError(DataError):
    """A dataset does not cover the wavelengths asked for (shadefit never extrapolates)."""


class UnknownNameError(UserError, KeyError):
    """An unknown metal, dataset, model or option name; lists the close matches."""

    def __str__(self) -> str:  # KeyError quotes its argument; show the message as is.
        return str(self.args[0]) if self.args else ""


def close_matches(name: str, valid: Iterable[str], *, limit: int = 5) -> list[str]:
    """Valid names that resemble ``name`` (case-insensitive), best first."""
    valid = list(valid)
    by_lower = {v.lower(): v for v in valid}
    hits = difflib.get_close_matches(name.lower(), list(by_lower), n=limit, cutoff=0.5)
    prefix = [v for v in valid if v.lower().startswith(name.lower()[:2]) and v.lower() not in hits]
    return [by_lower[h] for h in hits] + prefix[: max(0, limit - len(hits))]


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """Build the error for an unknown ``kind`` called ``name``."""
    valid = sorted(valid)
    matches = close_matches(name, valid)
    hint = f"; did you mean {', '.join(repr(m) for m in matches)}?" if matches else ""
    return UnknownNameError(f"unknown {kind} {name!r}{hint} (valid: {', '.join(valid)})")
