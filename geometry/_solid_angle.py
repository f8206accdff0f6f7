"""The exact solid angle of a triangle or a planar quad seen from a point.

Van Oosterom and Strackee 1983, "The solid angle of a plane triangle", IEEE Trans.
Biomed. Eng. 30(2), 125–126, doi:10.1109/TBME.1983.325207: with ``a, b, c`` the vertices
relative to the point and ``|·|`` their lengths,

    tan(Ω/2) = a·(b × c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|),

evaluated with ``atan2`` so that Ω is right for every triangle up to a hemisphere and
beyond (the denominator may be negative). The sign is the orientation: positive when
``a, b, c`` turn counter-clockwise seen from the point. Thesis III weighs every cube-map
texel and cluster by the solid angle it subtends from the shaded point.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array
from jax.typing import ArrayLike

__all__ = ["quad_solid_angle", "triangle_solid_angle"]


def triangle_solid_angle(point: ArrayLike, a: ArrayLike, b: ArrayLike, c: ArrayLike) -> Array:
    """Signed solid angle (steradians) of triangle ``a b c`` seen from ``point``; all
    ``(..., 3)``, broadcast. 0 for a degenerate triangle or a point in its plane."""
    p = jnp.asarray(point)
    ra, rb, rc = (jnp.asarray(v) - p for v in (a, b, c))
    la, lb, lc = (jnp.linalg.norm(v, axis=-1) for v in (ra, rb, rc))
    numerator = jnp.sum(ra * jnp.cross(rb, rc), axis=-1)
    denominator = (
        la * lb * lc
        + jnp.sum(ra * rb, axis=-1) * lc
        + jnp.sum(ra * rc, axis=-1) * lb
        + jnp.sum(rb * rc, axis=-1) * la
    )
    return 2 * jnp.arctan2(numerator, denominator)


def quad_solid_angle(
    point: ArrayLike, v0: ArrayLike, v1: ArrayLike, v2: ArrayLike, v3: ArrayLike
) -> Array:
    """Signed solid angle of the planar convex quad ``v0 v1 v2 v3`` (in order) seen from
    ``point``: its two triangles ``v0 v1 v2`` and ``v0 v2 v3``."""
    return triangle_solid_angle(point, v0, v1, v2) + triangle_solid_angle(point, v0, v2, v3)
