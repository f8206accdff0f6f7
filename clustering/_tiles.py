"""Tiles of the texel sums (thesis III's references, :func:`._reference.quad_sums`): the
quads cut into tiles of :data:`TILE` spatial neighbours (the leaves of a k-d tree of
their centres, :func:`kd_order`), each bounded by a sphere round the centres, so that a
batch of shaded points leaves out the tiles whose every term its lobe weighs by exactly
0.

Every lobe of :mod:`._lobes` is exactly 0 for a light below the shaded point's horizon
(``n·ω' ≤ 0``: the clamped cosine of the diffuse and Phong lobes, GGX's ``where``), and
Phong's also for a light behind its mirror direction ``r`` (``max(0, r·ω')^e`` with
``e > 0``); ``ω'`` is the direction to the quad's centre. A tile whose sphere (centre
``m``, radius ``R``) lies behind such a plane through ``x``,

    a·(m − x) + R·|a| < −margin,    margin = CULL_MARGIN · (|m − x| + R) · |a|,

for ``a = n`` (or ``a = r``) holds no centre ``c`` with ``a·(c − x) ≥ 0``, and the margin
is far above the rounding of the sum's own ``a·(c − x)`` (a few units in the last place
of ``|a| |c − x|``): the sum computes each of its terms as 0. Leaving them out changes
only the order of the additions (the last bits), not what is added. A tile is left out
of a batch when it is behind for every point of the batch; the points are batched as
the leaves of a k-d tree of their normals, so that a batch's horizons are alike.

In the default scene's frame references this leaves out 38 % of the terms of the Phong
lobe (the aluminium ball, 4,389 pixels against 6 × 128² texels; 46 % of them are 0) and
26 % of GGX's (the copper ball; 35 % are 0), and the sums take about half the time
(docs/performance.md, "The texel sums' tiles").
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["CULL_MARGIN", "TILE", "Tiles", "behind", "kd_order", "tiles"]

F64 = NDArray[np.float64]
#: Quads a tile holds (the last tile padded with terms that add exactly 0).
TILE = 64
#: A plane's test against a tile's sphere keeps this relative margin (module docstring).
CULL_MARGIN = 1e-9
#: Tile orders kept in this process, keyed by the digest of the quads' centres: the
#: receivers and lobes that sum over one map share one.
KEPT_ORDERS = 4
_ORDERS: OrderedDict[bytes, NDArray[np.int64]] = OrderedDict()
_ORDERS_LOCK = threading.Lock()


def kd_order(points: F64, leaf: int) -> NDArray[np.int64]:
    """An order of ``points`` ``(M, 3)`` whose runs of ``leaf`` (the last run shorter) are
    the leaves of a k-d tree: each group is split along its widest axis, the first part
    the ``leaf``-multiple nearest half of it that lies lowest, until no group holds more
    than ``leaf`` (one partition of every group at once a level: ``log2(M / leaf)``
    levels)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    count = len(p)
    order = np.arange(count)
    starts, sizes = np.zeros(1, np.int64), np.array([count], np.int64)
    while count and np.any(sizes > leaf):
        groups = len(starts)
        group = np.repeat(np.arange(groups), sizes)
        q = p[order]
        high = np.maximum.reduceat(q, starts, axis=0)
        low = np.minimum.reduceat(q, starts, axis=0)
        axis = np.argmax(high - low, axis=1)
        span = (high - low)[np.arange(groups), axis]
        span = np.where(span > 0, span, 1.0)
        along = axis[group]
        # Each group's coordinate along its axis, in [0, 1/2], after its group's number:
        # one partition at every group's start and split point splits them all.
        key = group + 0.5 * (q[np.arange(count), along] - low[group, along]) / span[group]
        split = sizes > leaf
        first = np.where(split, -(-(sizes // 2) // leaf) * leaf, sizes)
        kth = np.unique(np.concatenate([starts[1:], (starts + first)[split]]))
        order = order[np.argpartition(key, kth)]
        new_starts = np.concatenate([starts, (starts + first)[split]])
        new_sizes = np.concatenate([first, (sizes - first)[split]])
        by_start = np.argsort(new_starts, kind="stable")
        starts, sizes = new_starts[by_start], new_sizes[by_start]
    return order


class Tiles(NamedTuple):
    """Quads ``(T + 1, TILE, 4, 3)`` in tiles of spatial neighbours, their centres
    ``(T + 1, TILE, 3)`` and radiance ``(T + 1, TILE, 3)``, and each tile's bounding
    sphere of its centres (``centre`` ``(T, 3)``, ``radius`` ``(T,)``). The last tile,
    index ``T``, and the padding of the one before it are quads of four equal corners
    and zero radiance, whose terms are exactly 0 (their solid angle's numerator is 0)."""

    quads: F64
    centres: F64
    radiance: F64
    centre: F64
    radius: F64

    @property
    def occupied(self) -> int:
        """``T``, the tiles that hold quads (the index of the all-padding tile)."""
        return len(self.centre)


def tiles(quads: F64, radiance: F64) -> Tiles:
    """The quads ``(K, 4, 3)`` of ``radiance`` ``(K, 3)`` in tiles (:class:`Tiles`),
    those of zero radiance left out (their terms are exactly 0); ``K`` may be 0."""
    keep = np.any(radiance != 0.0, axis=1)
    quads, radiance = quads[keep], radiance[keep]
    count = -(-len(quads) // TILE)
    slots = (count + 1) * TILE
    padding = quads[0, 0] if len(quads) else np.zeros(3)
    tiled = np.empty((slots, 4, 3))
    tiled[:] = padding
    light = np.zeros((slots, 3))
    order = _tile_order(quads.mean(axis=1))
    tiled[: len(quads)] = quads[order]
    light[: len(quads)] = radiance[order]
    centres = tiled.mean(axis=1).reshape(count + 1, TILE, 3)
    real = (np.arange(slots) < len(quads)).reshape(count + 1, TILE)[:count]
    inside = centres[:count]
    weight = real[..., None].astype(np.float64)
    centre = np.sum(inside * weight, axis=1) / np.maximum(np.sum(weight, axis=1), 1.0)
    reach = np.linalg.norm(inside - centre[:, None, :], axis=-1)
    radius = np.max(np.where(real, reach, 0.0), axis=1)
    return Tiles(
        tiled.reshape(count + 1, TILE, 4, 3),
        centres,
        light.reshape(count + 1, TILE, 3),
        centre,
        radius,
    )


def _tile_order(centres: F64) -> NDArray[np.int64]:
    """:func:`kd_order` of the centres into tiles, kept for the next sum over them."""
    key = hashlib.blake2b(np.ascontiguousarray(centres).tobytes(), digest_size=16).digest()
    with _ORDERS_LOCK:
        order = _ORDERS.pop(key, None)
        if order is not None:
            _ORDERS[key] = order
            return order
    order = kd_order(centres, TILE)
    with _ORDERS_LOCK:
        _ORDERS[key] = order
        while len(_ORDERS) > KEPT_ORDERS:
            _ORDERS.popitem(last=False)
    return order


def behind(planes: F64, x: F64, centre: F64, radius: F64) -> NDArray[np.bool_]:
    """``(P, T)``: whether tile ``t``'s sphere (``centre`` ``(T, 3)``, ``radius``
    ``(T,)``) lies wholly behind the plane through ``x[p]`` ``(P, 3)`` of normal
    ``planes[p]`` ``(P, 3)`` (not unit), with the module docstring's margin."""
    towards = centre[None, :, :] - x[:, None, :]  # (P, T, 3)
    length = np.linalg.norm(planes, axis=1)[:, None]
    along = np.einsum("pc,ptc->pt", planes, towards)
    margin = CULL_MARGIN * (np.linalg.norm(towards, axis=-1) + radius[None, :]) * length
    return along + radius[None, :] * length < -margin
