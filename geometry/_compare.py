"""The GPU's view of a scene against the exact tracer's, pixel by pixel (the GPU checks
of the geometry issue): the same ray through each pixel centre, float32 against float64.

A pixel whose footprint spans a discontinuity cannot be compared: its corners (traced
too) see another shape than its centre, or another piece of a checker or grid pattern
(:func:`~geometry._patterns.pattern_piece`). Those are *edge* pixels: silhouettes,
shape boundaries, pattern edges; counted, and bounded by the checks. Of the rest, a pixel
where the GPU found another shape is a *mismatch*, and one where the GPU's point lies on
another pattern piece than the traced point (within float32 of a pattern edge) is a
*boundary* pixel; both are counted. Every other pixel must agree to float32 tolerance in
distance, radiance, position and normal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit.data.memo import memoised

from ._patterns import pattern_piece
from ._render import Images
from ._scene import CompiledScene
from ._tracer import SceneHit, trace_each
from ._views import View

__all__ = [
    "DISTANCE_TOLERANCE",
    "EDGE_LIMIT",
    "MISMATCH_LIMIT",
    "NORMAL_TOLERANCE",
    "RADIANCE_TOLERANCE",
    "Comparison",
    "compare_images",
    "corner_hits",
    "pattern_pieces",
    "summarise",
]

#: Relative distance error allowed of a float32 render (measured on the default room:
#: about 1e-6 at worst, from interpolating positions across large triangles).
DISTANCE_TOLERANCE = 1e-5
#: Radiance error allowed, relative to the scene's largest radiance (measured: 2e-7).
RADIANCE_TOLERANCE = 1e-5
#: Normal error allowed (unit vectors; measured: 4e-6 on sphere impostors, whose normal
#: comes from a float32 hit point).
NORMAL_TOLERANCE = 1e-4
#: At most this fraction of a view may be edge pixels (so most of it is compared), and
#: at most this fraction mismatched or on a pattern boundary.
EDGE_LIMIT = 0.5
MISMATCH_LIMIT = 1e-3


@dataclass(frozen=True)
class Comparison:
    """One view, GPU against traced."""

    pixels: int
    edge: int  # footprint spans a discontinuity: not compared
    mismatch: int  # another shape seen by the GPU
    boundary: int  # the GPU's point on another pattern piece (within float32 of an edge)
    distance_error: float  # the largest relative distance error of the compared pixels
    radiance_error: float  # the largest radiance error, relative to the scene's largest
    normal_error: float  # the largest normal error
    edge_mask: NDArray[np.bool_]  # (h, w)
    difference: NDArray[np.float64]  # (h, w, 3): |GPU − traced| radiance

    @property
    def compared(self) -> int:
        return self.pixels - self.edge - self.mismatch - self.boundary

    def as_dict(self) -> dict[str, float | int]:
        return {
            "pixels": self.pixels,
            "edge": self.edge,
            "mismatch": self.mismatch,
            "boundary": self.boundary,
            "compared": self.compared,
            "distance_error": self.distance_error,
            "radiance_error": self.radiance_error,
            "normal_error": self.normal_error,
        }


def pattern_pieces(
    scene: CompiledScene, shape: NDArray[np.int32], uv: NDArray[np.float64]
) -> NDArray[np.int32]:
    """The piece of each hit's radiance pattern (a checker's square, a grid's line or
    cell; −1 where nothing was hit): hits of one shape and facet in one piece see one
    constant or smooth radiance."""
    piece = pattern_piece(scene.patterns[np.maximum(shape, 0)], uv, np)
    return np.where(shape >= 0, piece, -1)


def corner_hits(scene: CompiledScene, views: Sequence[View]) -> list[SceneHit]:
    """The traced rays through every pixel corner of ``views`` (sharing one eye), in one
    batch (kept by :mod:`shadefit.data.memo`)."""

    def compute() -> list[SceneHit]:
        hits = trace_each(scene, views[0].eye, [v.corner_directions() for v in views])
        return [SceneHit(*(np.asarray(a) for a in hit)) for hit in hits]

    return memoised("geometry.corner_hits", (scene, tuple(views)), compute, code=("geometry",))


def compare_images(
    scene: CompiledScene, view: View, traced: Images, gpu: Images, corners: SceneHit | None = None
) -> Comparison:
    """Compare the GPU's ``gpu`` images of ``view`` with the ``traced`` ones (of the
    same ``scene``: the environment alone for a cube map); ``corners`` are the view's
    :func:`corner_hits` when traced already."""
    width, height = view.size
    hit = corners if corners is not None else corner_hits(scene, [view])[0]
    c_shape = np.asarray(hit.shape).reshape(height + 1, width + 1)
    c_facet = np.asarray(hit.facet).reshape(height + 1, width + 1)
    c_piece = pattern_pieces(scene, c_shape, np.asarray(hit.uv).reshape(height + 1, width + 1, 2))
    piece = pattern_pieces(scene, traced.shape, traced.uv)
    edge = np.zeros((height, width), bool)
    for dy in (0, 1):
        for dx in (0, 1):
            s = c_shape[dy : dy + height, dx : dx + width]
            f = c_facet[dy : dy + height, dx : dx + width]
            p = c_piece[dy : dy + height, dx : dx + width]
            edge |= (s != traced.shape) | (f != traced.facet) | (p != piece)
    mismatch = ~edge & (gpu.shape != traced.shape)
    gpu_piece = pattern_pieces(scene, gpu.shape, gpu.uv)
    boundary = ~edge & ~mismatch & (gpu_piece != piece)
    compared = ~edge & ~mismatch & ~boundary & (traced.shape >= 0)
    scale = scene.brightest()
    difference = np.abs(gpu.radiance - traced.radiance)

    finite_distance = np.where(compared, traced.distance, 1.0)

    def largest(values: NDArray[np.float64]) -> float:
        return float(np.max(values[compared])) if np.any(compared) else 0.0

    return Comparison(
        pixels=width * height,
        edge=int(edge.sum()),
        mismatch=int(mismatch.sum()),
        boundary=int(boundary.sum()),
        distance_error=largest(np.abs(gpu.distance - traced.distance) / finite_distance),
        radiance_error=largest(np.max(difference, axis=-1) / scale),
        normal_error=largest(np.max(np.abs(gpu.normal - traced.normal), axis=-1)),
        edge_mask=edge,
        difference=difference,
    )


def summarise(parts: list[Comparison]) -> dict[str, float | int]:
    """One view's figures from its images (a camera's one, a cube map's six faces)."""
    total = {
        k: sum(int(getattr(p, k)) for p in parts)
        for k in ("pixels", "edge", "mismatch", "boundary")
    }
    worst = {
        k: max(float(getattr(p, k)) for p in parts)
        for k in ("distance_error", "radiance_error", "normal_error")
    }
    compared = total["pixels"] - total["edge"] - total["mismatch"] - total["boundary"]
    return {
        **total,
        "compared": compared,
        "edge_fraction": total["edge"] / total["pixels"],
        "mismatch_fraction": (total["mismatch"] + total["boundary"]) / total["pixels"],
        **worst,
    }
