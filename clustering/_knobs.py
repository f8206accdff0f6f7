"""Thesis III's knobs, as scene files and results name them (DESIGN.md "III."): the
solid-angle variant and the clusters a face side (``oriented:8``), and the lobe a receiver
is shaded with (``diffuse``, ``phong:E``, ``ggx:A``). This module imports nothing heavy,
so a scene's tables are checked before any work.

The grammar of a knob (every error states it): ``VARIANT:M`` with ``VARIANT`` one of
:data:`VARIANTS` and ``M`` clusters a face side, 1–:data:`MAX_SIDE`, dividing the cube
map's texels a side.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = [
    "KNOB_GRAMMAR",
    "LOBES",
    "LOBE_GRAMMAR",
    "MAX_EXPONENT",
    "MAX_REFERENCE_SIZE",
    "MAX_SIDE",
    "VARIANTS",
    "Lobe",
    "check_side",
    "cluster_count",
    "knob",
    "parse_knob",
]

#: The solid-angle variants (DESIGN.md "III."), cheapest first.
VARIANTS = ("classical", "point", "disc", "oriented")
#: Clusters a face side at most.
MAX_SIDE = 64
#: The per-texel reference sums every texel of a cube map at most this many a side.
MAX_REFERENCE_SIZE = 512
LOBES = ("diffuse", "phong", "ggx")
#: Phong exponents up to this (a cosine power beyond it is a mirror at any resolution).
MAX_EXPONENT = 1e6
KNOB_GRAMMAR = f"a knob is VARIANT:M, VARIANT one of {', '.join(VARIANTS)}, M 1–{MAX_SIDE}"
LOBE_GRAMMAR = (
    f"a lobe is diffuse, phong:EXPONENT (0–{MAX_EXPONENT:g}) or ggx:ALPHA (0 < ALPHA ≤ 1)"
)
_WHOLE = re.compile(r"^[0-9]{1,6}$")
_NUMBER = re.compile(r"^[-+]?([0-9]+([.][0-9]*)?|[.][0-9]+)([eE][-+]?[0-9]+)?$")


def cluster_count(side: int) -> int:
    """Clusters (virtual lights) of ``side`` a face side: ``6 M²``."""
    return 6 * side * side


def check_side(side: int, size: int) -> None:
    """``side`` clusters a face side must divide the ``size`` texels a face side."""
    if isinstance(side, bool) or not isinstance(side, int) or not 1 <= side <= MAX_SIDE:
        raise ValueError(f"clusters a face side: expected a whole number 1–{MAX_SIDE}")
    if size % side:
        raise ValueError(
            f"{side} clusters a side do not divide the cube map's {size} texels a side"
        )


def knob(variant: str, side: int) -> str:
    """``oriented:8``."""
    return f"{variant}:{side}"


def parse_knob(text: str) -> tuple[str, int]:
    """``(variant, side)`` of a knob of :data:`KNOB_GRAMMAR`; a ValueError names what is
    wrong and states the grammar."""
    variant, colon, side = text.partition(":")
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; {KNOB_GRAMMAR}")
    if not colon or not _WHOLE.match(side) or not 1 <= int(side) <= MAX_SIDE:
        raise ValueError(f"{text!r}: {KNOB_GRAMMAR}")
    return variant, int(side)


@dataclass(frozen=True)
class Lobe:
    """``diffuse``, ``phong:E`` (exponent E ≥ 0) or ``ggx:A`` (α in (0, 1])."""

    kind: str
    parameter: float = 0.0

    @classmethod
    def parse(cls, text: str) -> Lobe:
        """The lobe of :data:`LOBE_GRAMMAR`; a ValueError names what is wrong."""
        kind, colon, value = text.partition(":")
        if kind == "diffuse" and not colon:
            return cls("diffuse")
        if kind not in ("phong", "ggx") or not value:
            raise ValueError(f"unknown lobe {text!r}; {LOBE_GRAMMAR}")
        if not _NUMBER.match(value):
            raise ValueError(f"lobe {text!r}: {value!r} is not a number; {LOBE_GRAMMAR}")
        number = float(value)
        if kind == "phong" and not (math.isfinite(number) and 0 <= number <= MAX_EXPONENT):
            raise ValueError(f"lobe {text!r}: a Phong exponent is 0 to {MAX_EXPONENT:g}")
        if kind == "ggx" and not (math.isfinite(number) and 0 < number <= 1):
            raise ValueError(f"lobe {text!r}: GGX's alpha is in (0, 1]")
        return cls(kind, number)

    @property
    def name(self) -> str:
        return self.kind if self.kind == "diffuse" else f"{self.kind}:{self.parameter:g}"

    @property
    def glossy(self) -> bool:
        return self.kind != "diffuse"
