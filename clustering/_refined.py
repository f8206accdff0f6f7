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
centre (:func:`edge_texels`, from the traced corner rays) are replaced by ``factor ×
factor`` sub-texels, each traced at its centre and cut from its own corner rays by its
own plane (the cube map of ``factor`` times the resolution, where it differs from the
map's):

    refined = per-texel sum + Σ_edge texels (Σ_sub-texels − the texel's own term).

The interior texels are exact up to the radiance's variation across one texel (second
order; none for constant and piecewise-constant patterns), so the refined sum converges
as uniform refinement would, at the cost of the edge texels only. Its convergence is
measured, not assumed: :func:`converged_reference` refines by 2, 4 and, where the two
differ by more than the caller's tolerance, 8, and reports the last difference. A
feature thinner than a texel that no corner or centre sees is missed (the grid
pattern's lines, 4 cm, are wider than the shipped scenes' texels). In a room of constant
walls the refined sum meets Lambert's closed form (a test checks it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit import geometry
from shadefit.data.memo import memoised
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
]

F64 = NDArray[np.float64]
#: The refinements tried in turn (sub-texels a side of an edge texel).
REFINEMENTS = (2, 4, 8)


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


def _sub_texels(
    environment: geometry.CompiledScene, texels: CubeTexels, edge: NDArray[np.bool_], factor: int
) -> tuple[F64, F64]:
    """World quads ``(M, 4, 3)`` and radiance ``(M, 3)`` of the ``factor²`` sub-texels of
    every edge texel, each traced at its centre and cut from its corner rays by its plane."""
    n, o = texels.size, np.asarray(texels.origin, np.float64)
    views = _cube_views(texels)
    offsets = (np.arange(factor) + 0.5) / factor
    quads, radiance = [], []
    for face in range(6):
        rows, cols = np.nonzero(edge[face])
        if not len(rows):
            continue
        inverse = np.linalg.inv(views[face].basis).T
        # Sub-texel centres and corners in the face's plane coordinates [-1, 1]².
        sy = (rows[:, None, None] + offsets[None, :, None]) * (2.0 / n) - 1.0
        sx = (cols[:, None, None] + offsets[None, None, :]) * (2.0 / n) - 1.0
        sy, sx = np.broadcast_arrays(sy, sx)
        half = 1.0 / (n * factor)
        centre = np.stack([sx, sy, np.ones_like(sx)], -1).reshape(-1, 3) @ inverse
        corner = (
            np.stack(
                [
                    np.stack([sx + ex * half, sy + ey * half, np.ones_like(sx)], -1).reshape(-1, 3)
                    for ex, ey in ((-1, -1), (1, -1), (1, 1), (-1, 1))
                ],
                axis=1,
            )
            @ inverse
        )  # (M, 4, 3), the order texel_quads uses
        unit = centre / np.linalg.norm(centre, axis=1, keepdims=True)
        hit = geometry.trace(environment, o, unit)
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
        quads.append(world)
        radiance.append(np.where(seen[:, None], np.asarray(hit.radiance), 0.0))
    if not quads:
        return np.zeros((0, 4, 3)), np.zeros((0, 3))
    return np.concatenate(quads), np.concatenate(radiance)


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
    """``(N, 3)``: :func:`texel_reference` with every edge texel refined into ``factor²``
    sub-texels (see the module docstring); kept by :mod:`shadefit.data.memo`."""
    if factor < 1 or texels.size * factor > 8 * MAX_REFERENCE_SIZE:
        raise ValueError(f"a refinement of 1 to {8 * MAX_REFERENCE_SIZE // texels.size}")
    xs, ns = np.asarray(x, np.float64), np.asarray(normal, np.float64)
    vs = None if view is None else np.asarray(view, np.float64)

    def compute() -> F64:
        base = texel_reference(texels, lobe, xs, ns, vs, fresnel)
        edge = edge_texels(environment, texels)
        if not edge.any():
            return base
        quads, radiance = _sub_texels(environment, texels, edge, factor)
        coarse_quads = texel_quads(texels).reshape(6, texels.size, texels.size, 4, 3)[edge]
        coarse_radiance = texels.radiance[edge]
        with float64():
            fine = quad_sums(quads, radiance, texels.size, lobe, xs, ns, vs, fresnel)
            coarse = quad_sums(
                coarse_quads, coarse_radiance, texels.size, lobe, xs, ns, vs, fresnel
            )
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
