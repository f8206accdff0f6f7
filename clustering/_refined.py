"""The reference thesis III's errors are measured against (issue 25): the integral of the
environment the reference point's cube map stores (visibility from the shaded point
ignored, as the clustering ignores it), without the map's own discretisation.

The per-texel sum (:func:`texel_reference`) is exact for a texel that sees one flat
piece of one surface of one radiance (its quad is cut from the corner rays by that
plane, its solid angle from the shaded point is exact), and wrong where a texel straddles
an edge: it takes one wall's plane and the radiance at its centre. Its error shrinks as
1/resolution and reads 0.1–0.4 % low on average in a room of constant walls at 64²; that
error is not the clustering's, so a reference that shares it flatters every estimate.

Here the texels whose corners see another shape, flat facet or pattern piece than their
centre (:func:`edge_texels`, from the traced corner rays) are refined as a quadtree: each
such cell is split into 2 × 2 cells, each traced at its centre and cut from its own
corner rays by its own plane (the texels of the cube map of twice the resolution); a
cell whose corners see the piece its centre sees stays as it is, one that straddles an
edge is split again, down to cells of ``1/factor`` of a texel:

    refined = per-texel sum + Σ_leaf cells − Σ_edge texels (the texel's own term).

Every cell that stays whole is exact up to the radiance's and the lobe's variation
across it (second order; no radiance variation for constant and piecewise-constant
patterns), as the map's interior texels are; only the cells along an edge are split, so
the work grows with the edges' length times the factor, not with the factor squared (a
uniform split of every edge texel into ``factor²`` cells took 780,736 cells at 8 on the
default scene's 128² map, against about a third of that). Its convergence is measured,
not assumed: :func:`converged_reference` refines by 2, 4 and, where the two differ by
more than the caller's tolerance, 8, and reports the last difference. A feature thinner
than a cell that no corner or centre sees is missed (the grid pattern's lines, 4 cm, are
wider than the shipped scenes' texels). In a room of constant walls the refined sum
meets Lambert's closed form (a test checks it).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit import geometry
from shadefit.data.memo import fingerprint, memoised
from shadefit.fresnel import float64

from ._cube import CLUSTERING_CODE, CubeTexels, cube_texels
from ._estimates import FresnelTable
from ._knobs import MAX_REFERENCE_SIZE, Lobe
from ._reference import PARALLEL, quad_sums, texel_quads, texel_reference

__all__ = [
    "FRAME_DIFFUSE_REFINEMENT",
    "FRAME_DIFFUSE_SIZE",
    "REFINEMENTS",
    "ConvergedReference",
    "FrameReference",
    "converged_reference",
    "edge_texels",
    "frame_reference",
    "refined_reference",
    "refinement_cells",
]

F64 = NDArray[np.float64]
#: The refinements tried in turn (the smallest cells a side of an edge texel).
REFINEMENTS = (2, 4, 8)
#: Refinement trees (their traced cells) kept in this process, the most recent first:
#: the refinements of one map by 2, 4 and 8 share their levels, and so do the receivers
#: and lobes that sum over one map.
KEPT_TREES = 2


def _cube_views(texels: CubeTexels) -> list[geometry.View]:
    return geometry.cube_views(tuple(float(v) for v in texels.origin), texels.size)  # type: ignore[arg-type]


def edge_texels(environment: geometry.CompiledScene, texels: CubeTexels) -> NDArray[np.bool_]:
    """``(6, n, n)``: the texels of ``texels`` (traced from ``environment``) whose corner
    rays see another shape, flat facet or pattern piece than their centre."""
    n = texels.size
    views = _cube_views(texels)
    corners = geometry.corner_hits(environment, views)
    centre_hit = geometry.trace_each(environment, views[0].eye, [v.directions() for v in views])
    edge = np.zeros((6, n, n), bool)
    for face, (corner, centre) in enumerate(zip(corners, centre_hit, strict=True)):
        keys = []
        for hit, shape in ((corner, (n + 1, n + 1)), (centre, (n, n))):
            s = np.asarray(hit.shape).reshape(shape)
            f = np.asarray(hit.facet).reshape(shape)
            uv = np.asarray(hit.uv).reshape((*shape, 2))
            piece = geometry.pattern_pieces(environment, s, uv)
            keys.append((s, f, piece))
        (cs, cf, cp), (s, f, p) = keys
        for dy in (0, 1):
            for dx in (0, 1):
                edge[face] |= (
                    (cs[dy : dy + n, dx : dx + n] != s)
                    | (cf[dy : dy + n, dx : dx + n] != f)
                    | (cp[dy : dy + n, dx : dx + n] != p)
                )
    return edge


class _Cells(NamedTuple):
    """The cells of one level of the quadtree: cell ``(face, row, col)`` of a cube map of
    ``resolution`` texels a side, its world quad ``(M, 4, 3)`` and radiance ``(M, 3)``, and
    the (shape, facet, pattern piece) its centre ray sees ``(M, 3)``."""

    resolution: int
    face: NDArray[np.int64]
    row: NDArray[np.int64]
    col: NDArray[np.int64]
    quads: F64
    radiance: F64
    key: NDArray[np.int64]


def _hit_keys(environment: geometry.CompiledScene, hit: geometry.SceneHit) -> NDArray[np.int64]:
    shape, uv = np.asarray(hit.shape), np.asarray(hit.uv)
    piece = geometry.pattern_pieces(environment, shape, uv)
    return np.stack([shape, np.asarray(hit.facet), piece], -1).astype(np.int64)


def _through(inverses: F64, face: NDArray[np.int64], sx: ArrayLike, sy: ArrayLike) -> F64:
    """World directions ``(..., 3)`` through face-plane points ``(sx, sy)`` in [−1, 1]²."""
    x, y = np.asarray(sx, np.float64), np.asarray(sy, np.float64)
    plane = np.stack([x, y, np.ones_like(x)], -1)
    return np.einsum("...i,...ij->...j", plane, inverses[face])


def _inverses(texels: CubeTexels) -> F64:
    return np.stack([np.linalg.inv(v.basis).T for v in _cube_views(texels)])


def _traced_cells(
    environment: geometry.CompiledScene,
    texels: CubeTexels,
    resolution: int,
    face: NDArray[np.int64],
    row: NDArray[np.int64],
    col: NDArray[np.int64],
) -> _Cells:
    """The cells ``(face, row, col)`` of the ``resolution``² map at ``texels.origin``, each
    traced at its centre and cut from its corner rays by the plane of what it sees."""
    o, inverses = np.asarray(texels.origin, np.float64), _inverses(texels)
    sy = (row + 0.5) * (2.0 / resolution) - 1.0
    sx = (col + 0.5) * (2.0 / resolution) - 1.0
    half = 1.0 / resolution
    centre = _through(inverses, face, sx, sy)
    corner = np.stack(
        [
            _through(inverses, face, sx + ex * half, sy + ey * half)
            for ex, ey in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ],
        axis=1,
    )  # (M, 4, 3), the order texel_quads uses
    hit = geometry.trace(environment, o, centre / np.linalg.norm(centre, axis=1, keepdims=True))
    seen = np.asarray(hit.shape) >= 0
    point, normal = np.asarray(hit.point), np.asarray(hit.normal)
    along = np.sum(normal[:, None, :] * corner, axis=-1)
    distance = np.sum(normal * (point - o), axis=-1)[:, None]
    depth = np.where(seen, np.linalg.norm(point - o, axis=-1), 0.0)[:, None]
    at_centre = depth / np.linalg.norm(corner, axis=-1)
    scale = np.where(
        np.abs(along) > PARALLEL,
        distance / np.where(np.abs(along) > PARALLEL, along, 1.0),
        at_centre,
    )
    scale = np.where(scale > 0, scale, at_centre)
    world = np.where(seen[:, None, None], o + scale[..., None] * corner, o)
    radiance = np.where(seen[:, None], np.asarray(hit.radiance), 0.0)
    return _Cells(resolution, face, row, col, world, radiance, _hit_keys(environment, hit))


def _cell_edges(
    environment: geometry.CompiledScene, texels: CubeTexels, cells: _Cells
) -> NDArray[np.bool_]:
    """``(M,)``: the cells whose corner rays see another piece than their centre (each
    corner point traced once, however many cells share it)."""
    m = cells.resolution
    rows = cells.row[:, None] + np.array([0, 0, 1, 1])
    cols = cells.col[:, None] + np.array([0, 1, 0, 1])
    code = (cells.face[:, None] * (m + 1) + rows) * (m + 1) + cols  # (M, 4)
    unique, inverse = np.unique(code, return_inverse=True)
    face, rest = np.divmod(unique, (m + 1) * (m + 1))
    row, col = np.divmod(rest, m + 1)
    directions = _through(_inverses(texels), face, col * (2.0 / m) - 1.0, row * (2.0 / m) - 1.0)
    hit = geometry.trace(
        environment,
        np.asarray(texels.origin, np.float64),
        directions / np.linalg.norm(directions, axis=1, keepdims=True),
    )
    keys = _hit_keys(environment, hit)[inverse.reshape(code.shape)]  # (M, 4, 3)
    return np.any(keys != cells.key[:, None, :], axis=(1, 2))


class _Tree:
    """The quadtree of one traced map's edge texels, its levels traced as they are
    first asked for: ``levels[l]`` holds the cells of ``1/2^l`` of a texel, ``splits[l]``
    which of them are split at level ``l + 1`` (at level 0, every one: the edge texels)."""

    def __init__(self, environment: geometry.CompiledScene, texels: CubeTexels) -> None:
        self.environment, self.texels = environment, texels
        edge = edge_texels(environment, texels)
        face, row, col = (a.astype(np.int64) for a in np.nonzero(edge))
        n = texels.size
        quads = texel_quads(texels).reshape(6, n, n, 4, 3)[edge]
        key = np.zeros((len(face), 3), np.int64)
        self.levels = [_Cells(n, face, row, col, quads, texels.radiance[edge], key)]
        self.splits: list[NDArray[np.bool_]] = [np.ones(len(face), bool)]

    def level(self, depth: int) -> _Cells:
        while len(self.levels) <= depth:
            parent = self.levels[-1]
            if len(self.splits) < len(self.levels):
                self.splits.append(_cell_edges(self.environment, self.texels, parent))
            split = self.splits[len(self.levels) - 1]
            a, b = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])
            face = np.repeat(parent.face[split], 4)
            row = (2 * parent.row[split][:, None] + a).reshape(-1)
            col = (2 * parent.col[split][:, None] + b).reshape(-1)
            self.levels.append(
                _traced_cells(self.environment, self.texels, 2 * parent.resolution, face, row, col)
            )
        return self.levels[depth]

    def leaves(self, depth: int) -> tuple[F64, F64]:
        """World quads and radiance of the cells that refine the edge texels down to
        ``1/2^depth`` of a texel: every level's unsplit cells, and all of the last's."""
        last = self.level(depth)  # the splits of the levels before are known now
        quads, radiance = [last.quads], [last.radiance]
        for level in range(1, depth):
            whole = ~self.splits[level]
            quads.append(self.levels[level].quads[whole])
            radiance.append(self.levels[level].radiance[whole])
        return np.concatenate(quads), np.concatenate(radiance)


_TREES: OrderedDict[str, _Tree] = OrderedDict()
_TREES_LOCK = threading.Lock()


def _tree(environment: geometry.CompiledScene, texels: CubeTexels) -> _Tree:
    key = fingerprint((environment, texels))
    with _TREES_LOCK:
        tree = _TREES.pop(key, None) or _Tree(environment, texels)
        _TREES[key] = tree
        while len(_TREES) > KEPT_TREES:
            _TREES.popitem(last=False)
        return tree


def refinement_cells(
    environment: geometry.CompiledScene, texels: CubeTexels, factor: int
) -> tuple[F64, F64]:
    """World quads ``(M, 4, 3)`` and radiance ``(M, 3)`` of the cells that refine the edge
    texels of ``texels`` down to ``1/factor`` of a texel (a power of two; see the module
    docstring); ``(0, 4, 3)`` where no texel is an edge."""
    if factor < 2 or factor & (factor - 1) or texels.size * factor > 8 * MAX_REFERENCE_SIZE:
        raise ValueError(
            f"a refinement is a power of two from 2 to {8 * MAX_REFERENCE_SIZE // texels.size}, "
            f"got {factor}"
        )
    tree = _tree(environment, texels)
    with _TREES_LOCK:
        if not len(tree.levels[0].face):
            return np.zeros((0, 4, 3)), np.zeros((0, 3))
        return tree.leaves(factor.bit_length() - 1)


def refined_reference(
    environment: geometry.CompiledScene,
    texels: CubeTexels,
    factor: int,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None = None,
    fresnel: FresnelTable | None = None,
) -> F64:
    """``(N, 3)``: :func:`texel_reference` with the edge texels refined down to cells of
    ``1/factor`` of a texel, a power of two (see the module docstring); kept by
    :mod:`shadefit.data.memo`."""
    if factor < 1 or factor & (factor - 1) or texels.size * factor > 8 * MAX_REFERENCE_SIZE:
        raise ValueError(
            f"a refinement is a power of two from 1 to {8 * MAX_REFERENCE_SIZE // texels.size}, "
            f"got {factor}"
        )
    xs, ns = np.asarray(x, np.float64), np.asarray(normal, np.float64)
    vs = None if view is None else np.asarray(view, np.float64)

    def compute() -> F64:
        base = texel_reference(texels, lobe, xs, ns, vs, fresnel)
        if factor == 1:
            return base
        tree = _tree(environment, texels)
        with _TREES_LOCK:
            edge = tree.levels[0]
            if not len(edge.face):
                return base
            quads, radiance = tree.leaves(factor.bit_length() - 1)
        with float64():
            fine = quad_sums(quads, radiance, texels.size, lobe, xs, ns, vs, fresnel)
            coarse = quad_sums(edge.quads, edge.radiance, texels.size, lobe, xs, ns, vs, fresnel)
        return base + fine - coarse

    key = (environment, texels, factor, lobe, xs, ns, vs, fresnel)
    return memoised("clustering.refined_reference", key, compute, code=CLUSTERING_CODE)


@dataclass(frozen=True)
class ConvergedReference:
    """The refined reference at ``factor``, and how far it moved from the one at half
    that refinement (``convergence``, in the receiver's metric); ``steps`` holds the
    refinements tried with the difference each made to the previous one."""

    value: F64
    factor: int
    convergence: float
    steps: tuple[tuple[int, float], ...]


def converged_reference(
    environment: geometry.CompiledScene,
    texels: CubeTexels,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None,
    fresnel: FresnelTable | None,
    difference: object,
    tolerance: float,
) -> ConvergedReference:
    """Refine by each of :data:`REFINEMENTS` in turn until the last two differ by at most
    ``tolerance`` in ``difference(a, b) -> float`` (the receiver's metric of ``a``
    against ``b``), or the last refinement is reached."""
    steps: list[tuple[int, float]] = []
    previous = refined_reference(
        environment, texels, REFINEMENTS[0], lobe, x, normal, view, fresnel
    )
    factor, change = REFINEMENTS[0], float("inf")
    for factor in REFINEMENTS[1:]:
        value = refined_reference(environment, texels, factor, lobe, x, normal, view, fresnel)
        change = float(difference(previous, value))  # type: ignore[operator]
        steps.append((factor, change))
        previous = value
        if change <= tolerance:
            break
    return ConvergedReference(previous, factor, change, tuple(steps))


#: The frame's reference for a diffuse receiver (:func:`frame_reference`): the cube map
#: it sums over, texels a side, and the refinement of its edge texels. The cosine lobe
#: varies slowly across a texel of this map, so a coarse base with edge texels refined
#: to the fine map's size is as exact as the fine sum (the convergence is measured
#: against the effect's reference at the pixels the two share).
FRAME_DIFFUSE_SIZE = 32
FRAME_DIFFUSE_REFINEMENT = 4


@dataclass(frozen=True)
class FrameReference:
    """The frame's reference at every pixel of a receiver, and how it was computed."""

    value: F64
    notes: dict[str, object]


def frame_reference(
    environment: geometry.CompiledScene,
    origin: tuple[float, float, float],
    cube_size: int,
    lobe: Lobe,
    x: ArrayLike,
    normal: ArrayLike,
    view: ArrayLike | None,
    fresnel: FresnelTable | None,
) -> FrameReference:
    """``(N, 3)``: the receiver's lobe integrated against ``environment`` as seen from
    ``origin`` at every frame pixel ``x`` (thesis III's integral, visibility from ``x``
    ignored as the clustering ignores it), on a cube map traced for the reference alone
    (not the run's map): for a diffuse lobe :data:`FRAME_DIFFUSE_SIZE` texels a side with
    the edge texels refined by :data:`FRAME_DIFFUSE_REFINEMENT`; for a glossy lobe the
    map's own ``cube_size`` (the lobe needs the fine texels everywhere)."""
    size = min(FRAME_DIFFUSE_SIZE, cube_size) if not lobe.glossy else cube_size
    views = geometry.ViewSet("cube", tuple(geometry.cube_views(origin, size)), environment)
    texels = cube_texels(geometry.traced_set(views), origin)
    if lobe.glossy:
        value = texel_reference(texels, lobe, x, normal, view, fresnel)
        notes: dict[str, object] = {
            "reference": "per-texel sum (exact solid angles from each pixel) over a traced "
            f"cube map of 6 x {size}^2",
        }
    else:
        factor = FRAME_DIFFUSE_REFINEMENT
        value = refined_reference(environment, texels, factor, lobe, x, normal, view, fresnel)
        notes = {
            "reference": f"per-texel sum over a traced cube map of 6 x {size}^2, its edge "
            f"texels refined into {factor}x{factor} sub-texels",
        }
    return FrameReference(value, {**notes, "cube_size": size})
