"""The shapes a glass is (issue 29): a sphere or an axis-aligned box, in metres. This
module imports nothing heavy, so a scene's glasses are read and checked before any
work; their paths are :mod:`._refraction`'s."""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["GlassBox", "GlassSphere", "glass_centre"]


class GlassSphere(NamedTuple):
    centre: tuple[float, float, float]
    radius: float


class GlassBox(NamedTuple):
    low: tuple[float, float, float]
    high: tuple[float, float, float]


def glass_centre(glass: GlassSphere | GlassBox) -> tuple[float, float, float]:
    """The point a glass's own distance map is rendered from: a sphere's centre, a
    box's midpoint (every direction from it meets the surface once: both are convex)."""
    if isinstance(glass, GlassSphere):
        return glass.centre
    low, high = glass.low, glass.high
    return ((low[0] + high[0]) / 2, (low[1] + high[1]) / 2, (low[2] + high[2]) / 2)
