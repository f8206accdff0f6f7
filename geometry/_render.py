"""A scene's views, twice: traced exactly (float64, :func:`~geometry.trace`) and
rasterised on the GPU (float32, :func:`glrun.render_gbuffers`), as images of the same
layout (row 0 at the bottom), with cube maps assembled face by face.

The GPU draws the shapes and the tracer traces them from the same
:class:`~geometry.CompiledScene`; the radiance patterns are the same formulas in JAX and
GLSL (:mod:`._patterns`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit import glrun
from shadefit.data.memo import memoised

from ._patterns import RADIANCE_GLSL
from ._scene import CompiledScene, SceneGeometry
from ._tracer import SceneArrays, SceneHit, trace_each
from ._views import View, camera_view, cube_views

__all__ = [
    "Images",
    "ViewSet",
    "clip_planes",
    "gpu_images",
    "gpu_set",
    "scene_views",
    "traced_images",
    "traced_set",
    "view_set",
]

#: Near and far planes as fractions of the scene's bounding diagonal: the far plane
#: lies beyond every point seen from inside the room, the near plane closer than any
#: surface a validated reference point or camera sees.
NEAR_FRACTION = 1e-3
FAR_FRACTION = 2.0


@dataclass(frozen=True)
class Images:
    """One view's images ``(height, width, ...)``: radiance, distance from the eye
    (``+inf`` where nothing is seen), world position, normal, surface coordinates and
    shape id (−1: nothing)."""

    radiance: NDArray[np.float64]
    distance: NDArray[np.float64]
    position: NDArray[np.float64]
    normal: NDArray[np.float64]
    uv: NDArray[np.float64]
    shape: NDArray[np.int32]
    facet: NDArray[np.int32] | None = None  # traced only: the flat piece (see SceneHit)


def clip_planes(scene: CompiledScene) -> tuple[float, float]:
    points = [scene.triangles.reshape(-1, 3)]
    if len(scene.sphere_radius):
        r = scene.sphere_radius[:, None]
        points += [scene.sphere_centre - r, scene.sphere_centre + r]
    every = np.concatenate(points)
    diagonal = float(np.linalg.norm(every.max(axis=0) - every.min(axis=0)))
    return NEAR_FRACTION * diagonal, FAR_FRACTION * diagonal


def raster_scene(scene: CompiledScene) -> glrun.RasterScene:
    tris = scene.triangles
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return glrun.RasterScene(
        triangles=tris,
        triangle_uvs=scene.triangle_uvs,
        triangle_normals=normals,
        triangle_shape=scene.triangle_shape,
        sphere_centre=scene.sphere_centre,
        sphere_radius=scene.sphere_radius,
        sphere_rotation=scene.sphere_rotation,
        sphere_shape=scene.sphere_shape,
        table=scene.patterns.reshape(-1, 4, 4),
        shading=RADIANCE_GLSL,
    )


def gpu_images(scene: CompiledScene, views: Sequence[View]) -> list[Images]:
    """Every view rasterised on the GPU (float32 values, as float64 arrays)."""
    near, far = clip_planes(scene)
    buffers = glrun.render_gbuffers(
        raster_scene(scene),
        [glrun.RasterView(v.matrix(near, far), v.eye, v.size) for v in views],
    )
    out = []
    for b in buffers:
        seen = b.shape >= 0
        out.append(
            Images(
                radiance=b.radiance.astype(np.float64),
                distance=np.where(seen, b.distance, np.inf),
                position=b.position.astype(np.float64),
                normal=b.normal.astype(np.float64),
                uv=b.uv.astype(np.float64),
                shape=b.shape,
            )
        )
    return out


def traced_images(scene: CompiledScene | SceneArrays, view: View) -> Images:
    """The view traced exactly: the ray through every pixel centre."""
    return _images(trace_each(scene, view.eye, [view.directions()])[0], view)


def _images(hit: SceneHit, view: View) -> Images:
    width, height = view.size
    shape = (height, width)
    return Images(
        radiance=np.asarray(hit.radiance).reshape(*shape, 3),
        distance=np.asarray(hit.t).reshape(shape),
        position=np.asarray(hit.point).reshape(*shape, 3),
        normal=np.asarray(hit.normal).reshape(*shape, 3),
        uv=np.asarray(hit.uv).reshape(*shape, 2),
        shape=np.asarray(hit.shape).reshape(shape).astype(np.int32),
        facet=np.asarray(hit.facet).reshape(shape).astype(np.int32),
    )


@dataclass(frozen=True)
class ViewSet:
    """A named view of a scene: ``camera`` (one image), or ``cube:POINT`` (six faces
    from a reference point, of the environment alone: metals left out)."""

    name: str
    views: tuple[View, ...]
    scene: CompiledScene

    @property
    def cube(self) -> bool:
        return len(self.views) == 6


def view_set(geometry: SceneGeometry, compiled: CompiledScene, name: str) -> ViewSet:
    """``camera`` or ``cube:POINT`` of ``geometry``; a ValueError names what exists."""
    if name == "camera":
        if geometry.camera is None:
            raise ValueError("the scene has no [camera]")
        return ViewSet(name, (camera_view(geometry.camera),), compiled)
    kind, _, point = name.partition(":")
    if kind != "cube" or not point:
        raise ValueError(f"a view is `camera` or `cube:POINT`, got {name!r}")
    try:
        reference = geometry.point(point)
    except KeyError as error:
        raise ValueError(str(error.args[0])) from None
    return ViewSet(
        name,
        tuple(cube_views(reference.position, reference.cube_size)),
        compiled.without_reflectors(),
    )


def scene_views(geometry: SceneGeometry, compiled: CompiledScene) -> list[ViewSet]:
    """Every view a scene defines: its camera, then a cube map per reference point."""
    names = (["camera"] if geometry.camera else []) + [f"cube:{p.name}" for p in geometry.points]
    return [view_set(geometry, compiled, name) for name in names]


def traced_set(views: ViewSet) -> list[Images]:
    """Every image of the set, traced in one batch of rays (they share one eye); kept by
    :mod:`shadefit.data.memo` under the scene's arrays and the views."""

    def compute() -> list[Images]:
        hits = trace_each(views.scene, views.views[0].eye, [v.directions() for v in views.views])
        return [_images(hit, v) for hit, v in zip(hits, views.views, strict=True)]

    return memoised("geometry.traced_set", views, compute, code=("geometry",))


def gpu_set(views: ViewSet) -> list[Images]:
    return gpu_images(views.scene, views.views)
