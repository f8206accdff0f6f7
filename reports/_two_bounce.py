"""Two bounces for a reflector that sees other reflectors (issue 29; a reflector's
``bounces = 2``): its cube map rendered with the other reflectors in it, each shaded by
its own chosen lookup of its own map (one pass per bounce, as engines do with a second
probe pass), against the exact two-bounce trace.

- **The reference** (:func:`two_bounce_samples`): the reflected ray of each of the
  reflector's samples is traced through the scene with the other reflectors (not the
  reflector itself, nor the metal shapes that are not reflectors: none is in any map);
  where it meets another reflector ``Y``, the mirror ray there is traced through the
  environment (the scene without the metals: a third bounce is not followed) and its
  radiance times ``Y``'s exact spectral Fresnel at that incidence is the sample's.
- **The map** (:func:`two_bounce_map`): the cube map traced from the reflector's point
  through the same scene; every texel that shows ``Y`` is shaded by ``Y``'s emitted
  method on ``Y``'s one-bounce map at the texel's point, times ``Y``'s exact Fresnel (on
  the GPU: ``Y``'s emitted ``reflect_<Y>`` function, its Fresnel included).

The second pass shades the other reflectors with the method each was chosen on one
bounce: a reflector whose own choice changes on two bounces is drawn, in the others'
maps, by its one-bounce method (the report says which).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from shadefit import geometry, reflect
from shadefit.data.memo import memoised
from shadefit.fresnel import ColourSettings, float64, load_metal, rgb_reflectance

__all__ = ["Bouncer", "scene_for", "two_bounce_map", "two_bounce_samples", "with_gpu_texels"]

F64 = NDArray[np.float64]
#: The subpackages whose code computes the second bounce (memo keys).
_CODE = ("reports", "reflect", "geometry", "fresnel")


class Bouncer(NamedTuple):
    """Another reflector as a second bounce sees it: its shape id, its one-bounce map
    and reference point, the method that shades it, and its metal."""

    shape: int
    cube: reflect.CubeMap
    origin: F64
    method: reflect.Method
    metal: str


def scene_for(compiled: geometry.CompiledScene, shape: int, others: list[Bouncer]) -> Any:
    """The scene a two-bounce reflector's map and reference see: every shape but the
    metals, and the other reflectors."""
    keep = np.zeros(len(compiled.shape_names), bool)
    keep[[b.shape for b in others]] = True
    keep[shape] = False
    return compiled.without(compiled.reflector & ~keep)


def _second(
    bouncers: dict[int, Bouncer],
    environment: geometry.CompiledScene,
    point: F64,
    normal: F64,
    incoming: F64,
    shape: NDArray[np.int32],
    room: tuple[F64, F64],
    settings: ColourSettings,
    exact: bool,
) -> tuple[F64, NDArray[np.bool_]]:
    """The radiance leaving the reflectors' points ``point`` (normal ``normal``) towards
    ``-incoming``: exact (traced) or by each one's method on its map; and where a
    reflector was met."""
    radiance = np.zeros((len(point), 3))
    met = np.zeros(len(point), bool)
    for b in bouncers.values():
        on = shape == b.shape
        if not on.any():
            continue
        met |= on
        n, d = normal[on], incoming[on]
        cos = np.clip(-np.sum(d * n, axis=1), 0.0, 1.0)
        mirror = d + 2.0 * cos[:, None] * n
        mirror /= np.linalg.norm(mirror, axis=1, keepdims=True)
        if exact:
            hit = geometry.trace(environment, point[on] + reflect.RAY_OFFSET * n, mirror)
            seen = hit.radiance
        else:
            samples = reflect.Samples(
                point[on],
                mirror,
                n,
                cos,
                np.full(int(on.sum()), -1),
                point[on],
                np.full(int(on.sum()), -1, np.int32),
                np.zeros((int(on.sum()), 3)),
                np.zeros(int(on.sum()), bool),
            )
            seen = reflect.evaluate(b.method, b.cube, samples, b.origin, room).radiance
        with float64():
            fresnel = np.asarray(rgb_reflectance(load_metal(b.metal).constants, cos, settings))
        radiance[on] = seen * fresnel
    return radiance, met


def two_bounce_samples(
    samples: reflect.Samples,
    compiled: geometry.CompiledScene,
    shape: int,
    others: list[Bouncer],
    origin: F64,
    room: tuple[F64, F64],
    settings: ColourSettings,
) -> tuple[reflect.Samples, NDArray[np.bool_]]:
    """``samples`` with the exact two-bounce reference (module docstring), and which of
    them see another reflector first (kept by :mod:`shadefit.data.memo`)."""
    inputs = (samples, compiled, shape, others, np.asarray(origin, np.float64), room, settings)
    return memoised(
        "reports.two_bounce_samples",
        inputs,
        lambda: _two_bounce_samples(samples, compiled, shape, others, origin, room, settings),
        code=_CODE,
    )


def _two_bounce_samples(
    samples: reflect.Samples,
    compiled: geometry.CompiledScene,
    shape: int,
    others: list[Bouncer],
    origin: F64,
    room: tuple[F64, F64],
    settings: ColourSettings,
) -> tuple[reflect.Samples, NDArray[np.bool_]]:
    scene = scene_for(compiled, shape, others)
    environment = compiled.without_reflectors()
    with float64():
        hit = geometry.trace(scene, samples.x + reflect.RAY_OFFSET * samples.normal, samples.r)
        seen_from = hit.point - origin
        distance = np.linalg.norm(seen_from, axis=1)
        back = geometry.trace(scene, origin, seen_from / np.maximum(distance, 1e-300)[:, None])
    hidden = ~(np.abs(back.t - distance) <= reflect.HIDDEN_TOLERANCE * np.maximum(distance, 1.0))
    bouncers = {b.shape: b for b in others}
    second, met = _second(
        bouncers,
        environment,
        hit.point,
        hit.normal,
        samples.r,
        hit.shape,
        room,
        settings,
        exact=True,
    )
    radiance = np.where(met[:, None], second, hit.radiance)
    out = replace(samples, hit=hit.point, hit_shape=hit.shape, hit_radiance=radiance, hidden=hidden)
    return out, met


def two_bounce_map(
    views: geometry.ViewSet,
    compiled: geometry.CompiledScene,
    shape: int,
    others: list[Bouncer],
    room: tuple[F64, F64],
    settings: ColourSettings,
) -> tuple[reflect.CubeMap, F64, F64, F64, NDArray[np.bool_]]:
    """The reflector's second-pass map from ``views`` (its point's cube views; their
    scene is replaced by :func:`scene_for`), the other reflectors' texels shaded by
    their methods; and those texels' points, normals and view directions (flat, for the
    GPU's own shading of them) and where they are (kept by :mod:`shadefit.data.memo`)."""
    return memoised(
        "reports.two_bounce_map",
        (views, compiled, shape, others, room, settings),
        lambda: _two_bounce_map(views, compiled, shape, others, room, settings),
        code=_CODE,
    )


def _two_bounce_map(
    views: geometry.ViewSet,
    compiled: geometry.CompiledScene,
    shape: int,
    others: list[Bouncer],
    room: tuple[F64, F64],
    settings: ColourSettings,
) -> tuple[reflect.CubeMap, F64, F64, F64, NDArray[np.bool_]]:
    scene = scene_for(compiled, shape, others)
    faces = geometry.traced_set(geometry.ViewSet(views.name, views.views, scene))
    cube = reflect.cube_map(faces)
    position = np.stack([f.position for f in faces]).reshape(-1, 3)
    normal = np.stack([f.normal for f in faces]).reshape(-1, 3)
    origin = np.asarray(views.views[0].eye, np.float64)
    towards = position - origin
    towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-300)
    shapes = np.asarray(cube.shape).reshape(-1)
    second, met = _second(
        {b.shape: b for b in others},
        compiled.without_reflectors(),
        position,
        normal,
        towards,
        shapes,
        room,
        settings,
        exact=False,
    )
    rgba = np.array(cube.rgba).reshape(-1, 4)
    rgba[met, :3] = second[met]
    shaded = reflect.CubeMap(rgba.reshape(np.shape(cube.rgba)), cube.shape)
    return shaded, position[met], normal[met], towards[met], met


def with_gpu_texels(
    gpu_map: reflect.CubeMap, traced: reflect.CubeMap, met: NDArray[np.bool_], radiance: F64
) -> reflect.CubeMap:
    """The GPU's one-bounce map of the reflector's point with the other reflectors'
    texels (``met``, from the traced second-pass map: their distance and shape) shaded
    by the GPU (``radiance``: their emitted functions' output)."""
    rgba = np.array(gpu_map.rgba, np.float64).reshape(-1, 4)
    shape = np.array(gpu_map.shape).reshape(-1)
    traced_rgba = np.asarray(traced.rgba).reshape(-1, 4)
    rgba[met, 3] = traced_rgba[met, 3]
    rgba[met, :3] = radiance
    shape[met] = np.asarray(traced.shape).reshape(-1)[met]
    return reflect.CubeMap(
        rgba.reshape(np.shape(gpu_map.rgba)), shape.reshape(np.shape(gpu_map.shape))
    )
