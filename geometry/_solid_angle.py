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


def _components(point: ArrayLike, *vertices: ArrayLike) -> list[tuple[Array, Array, Array]]:
    """Each vertex relative to ``point`` as its three components, each broadcast alone:
    XLA fuses the arithmetic of separate components into one loop, where reductions over
    a length-3 axis would materialise every intermediate (8 times slower, measured)."""
    p = jnp.asarray(point)
    out = []
    for v in vertices:
        v = jnp.asarray(v)
        out.append((v[..., 0] - p[..., 0], v[..., 1] - p[..., 1], v[..., 2] - p[..., 2]))
    return out


def _dot(u: tuple[Array, Array, Array], v: tuple[Array, Array, Array]) -> Array:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _length(u: tuple[Array, Array, Array]) -> Array:
    return jnp.sqrt(_dot(u, u))


def _half_angle_parts(
    a: tuple[Array, Array, Array],
    b: tuple[Array, Array, Array],
    c: tuple[Array, Array, Array],
    la: Array,
    lb: Array,
    lc: Array,
) -> tuple[Array, Array]:
    """The numerator and denominator of Van Oosterom and Strackee's ``tan(Ω/2)``."""
    cross = (b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0])
    numerator = _dot(a, cross)
    denominator = la * lb * lc + _dot(a, b) * lc + _dot(a, c) * lb + _dot(b, c) * la
    return numerator, denominator


def triangle_solid_angle(point: ArrayLike, a: ArrayLike, b: ArrayLike, c: ArrayLike) -> Array:
    """Signed solid angle (steradians) of triangle ``a b c`` seen from ``point``; all
    ``(..., 3)``, broadcast. 0 for a degenerate triangle or a point in its plane."""
    ra, rb, rc = _components(point, a, b, c)
    y, x = _half_angle_parts(ra, rb, rc, _length(ra), _length(rb), _length(rc))
    return 2 * jnp.arctan2(y, x)


def quad_solid_angle(
    point: ArrayLike, v0: ArrayLike, v1: ArrayLike, v2: ArrayLike, v3: ArrayLike
) -> Array:
    """Signed solid angle of the planar convex quad ``v0 v1 v2 v3`` (in order) seen from
    ``point``: its two triangles ``v0 v1 v2`` and ``v0 v2 v3`` (sharing two lengths).

    Each triangle's half angle is the argument of ``x + iy`` (its denominator and
    numerator), so their sum is the argument of the product of the two: one ``atan2``
    instead of two (XLA's float64 ``atan2`` costs as much as the rest of the solid angle:
    12.5 against 21 ns a pair in thesis III's texel sums, measured). It is the sum itself,
    not modulo 2π, because a convex planar quad seen from a point off its plane subtends
    less than a hemisphere: both half angles have the orientation's sign and add to less
    than π in magnitude. The product's components are products of lengths cubed, far
    from overflow for scenes in metres."""
    r = _components(point, v0, v1, v2, v3)
    lengths = [_length(v) for v in r]
    y1, x1 = _half_angle_parts(r[0], r[1], r[2], lengths[0], lengths[1], lengths[2])
    y2, x2 = _half_angle_parts(r[0], r[2], r[3], lengths[0], lengths[2], lengths[3])
    return 2 * jnp.arctan2(y1 * x2 + x1 * y2, x1 * x2 - y1 * y2)
