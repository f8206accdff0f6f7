"""Refraction through a glass object by distance impostors (issue 29; the refraction of
Szirmay-Kalos, Aszódi, Lazányi and Premecz, "Approximate Ray-Tracing on the GPU with
Distance Impostors", Eurographics 2005), in JAX (float64), each step the mirror of
the GLSL that :mod:`fits._refract_emit` writes (conventions: docs/conventions.md).

Two distance maps take part:

- the **glass's own map** (:func:`glass_map`), rendered from its centre ``c``: per texel
  the outward unit normal (RGB) and the distance from ``c`` to the surface (A), of the
  glass alone;
- the **room's map** (:class:`CubeMap` of thesis II), rendered from the reference point
  ``o`` without the glass, as for the reflectors.

A camera ray (unit ``view``) meets the glass at ``x`` with outward normal ``n``. The
refracted ray ``t`` (Snell; GLSL's ``refract(view, n, 1/η)``) runs inside; its exit is
found on the glass's map with the same search as a reflection's hit on the room's map
(:func:`lookup`: the residual ``1 − |p|/|p'|`` is positive inside the glass, zero on
its surface). The search starts half way along the shorter of two chords from the
piece's start ``x``: the chord of the sphere about ``c`` through ``x`` (``−2(x − c)·t``,
where positive) and the way to the glass's bounding box; at least
:data:`INSIDE_OFFSET` along. At ``x`` itself the residual is already zero, a root the
fixed point and the secant can settle on; half way it is positive on a convex glass, and
on a sphere the thesis's start ``d₀`` from there is the exact exit. This start is ours,
not the paper's. The exit is the search's point, its normal the map's texel in that
direction from ``c``. There the ray leaves by
Snell's law, or, past the critical angle, is totally reflected and searched again: at
most :data:`MAX_SEGMENTS` straight pieces inside, after which the ray is ``trapped``
(weight 0, as the exact trace's trapped rays). A search that answers a direction, not
a point (thesis II's codes 1 and 3), ends the path: the ray goes on undeflected from the
piece's start; the robust search's box proxy (code 2) is a point and is used.
From the exit the environment is found on the room's map by the environment method.

The weight of the transmitted ray is the engine's: Schlick's reflectance with
``F0 = ((η − 1)/(η + 1))²`` at each interface, ``(1 − F(cos θ_in))·(1 − F(cos θ_out))``
with the outside cosine at both (reciprocity: the exit's outside cosine is the angle
Schlick's formula is exact to the same degree at as at the entry). Dispersion is one
lookup per channel, each with its channel's ``η``.

The **classical** baseline is what engines do without a distance map: one refraction at
the entry, the refracted direction looked up in the room's map as if infinitely far,
weighted ``1 − F(cos θ_in)``.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array

from shadefit import geometry
from shadefit.fresnel import float64

from ._environment import CubeMap, Environment, fetch
from ._knobs import RefractMethod
from ._methods import lookup

__all__ = [
    "INSIDE_OFFSET",
    "MAX_SEGMENTS",
    "REFRACT_CODES",
    "RefractLookup",
    "channel_reflectance",
    "glass_map",
    "refract_lookup",
    "schlick_dielectric",
]

#: Straight pieces of the ray inside the glass the method follows at most (the first,
#: then one after each total internal reflection).
MAX_SEGMENTS = 3
#: A search inside the glass starts at least this far (metres) along the ray from the
#: surface point the piece starts at (in float32 on the GPU: well above its rounding at
#: 1 m), so that the box proxy and the linear search start strictly inside.
INSIDE_OFFSET = 1e-4
#: What :func:`refract_lookup`'s codes mean (several may add up).
REFRACT_CODES = {
    0: "found",
    1: "the environment lookup fell back (thesis II's codes 1-3)",
    4: "the exit search answered no point (codes 1, 3): the ray goes on undeflected",
    8: "trapped: still totally reflected after MAX_SEGMENTS pieces; weight 0",
}


class RefractLookup(NamedTuple):
    """One channel's answer per ray: where to read the room's map (from ``o``), the
    transmitted ray's weight, the code (:data:`REFRACT_CODES`), the pieces inside, and
    the exit ray (JAX arrays, or NumPy ones once measured)."""

    direction: Array | np.ndarray  # (N, 3)
    weight: Array | np.ndarray  # (N,)
    code: Array | np.ndarray  # (N,) int32
    segments: Array | np.ndarray  # (N,) int32
    exit_point: Array | np.ndarray  # (N, 3) world
    exit_direction: Array | np.ndarray  # (N, 3)


def glass_map(glass: geometry.GlassSphere | geometry.GlassBox, size: int) -> CubeMap:
    """The glass's own distance map, ``size`` texels a side, from its centre
    (:func:`geometry.glass_centre`): the outward normal in RGB, the distance in A, at
    every texel centre's direction, traced exactly (float64)."""
    if not 1 <= size <= 4096:
        raise ValueError(f"a glass map is 1 to 4096 texels a side, got {size}")
    directions = geometry.cube_directions(size).reshape(-1, 3)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    centre = np.broadcast_to(np.asarray(geometry.glass_centre(glass), np.float64), directions.shape)
    with float64():
        hit = geometry.glass_hit(glass, centre, directions)
        rgba = np.concatenate([np.asarray(hit.normal), np.asarray(hit.t)[:, None]], axis=1)
    return CubeMap(rgba.reshape(6, size, size, 4), np.zeros((6, size, size), np.int32))


def schlick_dielectric(eta: Array | float, cos_theta: Array) -> Array:
    """Schlick's reflectance of a dielectric of relative index ``eta`` at the outside
    cosine (``sf_refract_schlick``)."""
    f0 = ((eta - 1.0) / (eta + 1.0)) ** 2
    return f0 + (1.0 - f0) * (1.0 - cos_theta) ** 5


def channel_reflectance(
    fresnel: Callable[[Array], Array] | None, eta: float | Array, channel: int | Array
) -> Callable[[Array], Array]:
    """One channel's reflectance at the air-side cosine: channel ``channel`` of
    ``fresnel`` (cos θ → RGB, e.g. :class:`fits.EmittedFresnel`), or Schlick with F0
    from ``eta`` where it is None. By reciprocity one curve serves both interfaces: the
    light leaving the glass crosses with the same pair of angles as light entering."""
    if fresnel is None:
        return partial(schlick_dielectric, eta)
    return lambda cos_theta: fresnel(cos_theta)[..., channel]


def _leave(ray: Array, normal: Array, eta: Array | float) -> tuple[Array, Array, Array]:
    """``sf_refract_leave``: the ray inside meets the surface of outward ``normal``; the
    direction out (or the mirror direction), the outside cosine, and whether it is
    totally reflected."""
    c = jnp.clip(jnp.sum(normal * ray, axis=1), 0.0, 1.0)
    k = 1.0 - eta * eta * (1.0 - c * c)
    total = k <= 0
    root = jnp.sqrt(jnp.where(total, 0.0, k))
    out = eta * ray + (root - eta * c)[:, None] * normal
    out = out / jnp.linalg.norm(out, axis=1, keepdims=True)
    mirror = ray - 2.0 * c[:, None] * normal
    return jnp.where(total[:, None], mirror, out), root, total


def _ahead(x: Array, t: Array, low: Array, high: Array) -> Array:
    """``sf_refract_ahead``: where a piece's exit search starts along ``x + t·d``."""
    safe = jnp.where(jnp.abs(t) < 1e-30, 1e-30, t)
    far = jnp.min(jnp.maximum((low - x) / safe, (high - x) / safe), axis=1)
    chord = -2.0 * jnp.sum(x * t, axis=1)
    ahead = 0.5 * jnp.where(chord > 0, jnp.minimum(far, chord), far)
    return jnp.where((ahead >= INSIDE_OFFSET) & jnp.isfinite(ahead), ahead, INSIDE_OFFSET)


def refract_lookup(
    method: RefractMethod,
    glass: Environment,
    centre: Array,
    glass_box: tuple[Array, Array],
    environment: Environment,
    probe: Array,
    room: tuple[Array, Array],
    x: Array,
    view: Array,
    normal: Array,
    eta: float | Array,
    reflectance: Callable[[Array], Array] | None = None,
) -> RefractLookup:
    """``method``'s transmitted ray for entry points ``x`` ``(N, 3)`` (world), unit eye
    directions ``view`` and outward unit normals ``normal`` there, and one channel's
    index ``eta`` (> 1) relative to the room: module docstring; step for step the
    emitted ``refract_<name>_ray``. ``glass`` is the glass's map (or its
    :class:`ExactEnvironment`) from ``centre``, ``glass_box`` its bounding box relative
    to ``centre``; ``environment`` the room's map from ``probe`` and ``room`` the room's
    box (world). ``reflectance`` is this channel's Fresnel reflectance at the cosine on
    the air's side (:func:`channel_reflectance`: an emitted ``fresnel_<glass>``); None:
    Schlick with F0 from ``eta`` (``sf_refract_schlick``)."""
    n = x.shape[0]
    if reflectance is None:
        reflectance = partial(schlick_dielectric, eta)
    cos_in = jnp.clip(-jnp.sum(view * normal, axis=1), 0.0, 1.0)
    ray, _ = geometry.refract(view, normal, jnp.full(n, eta))
    weight = 1.0 - reflectance(cos_in)
    low, high = room[0] - probe, room[1] - probe
    if method.exit is None:
        found = lookup(method.environment, environment, x - probe, ray, (low, high))
        code = jnp.where(found.code > 0, 1, 0).astype(jnp.int32)
        return RefractLookup(found.direction, weight, code, jnp.zeros(n, jnp.int32), x, ray)
    start = x - centre
    inside = jnp.ones(n, bool)  # still looking for the way out
    failed = jnp.zeros(n, bool)
    segments = jnp.zeros(n, jnp.int32)
    for _ in range(MAX_SEGMENTS):
        ahead = _ahead(start, ray, glass_box[0], glass_box[1])
        hit = lookup(method.exit, glass, start + ahead[:, None] * ray, ray, glass_box)
        segments = segments + inside.astype(jnp.int32)
        # codes 1 and 3 answer a direction, not a point: undeflected from where it is
        # (code 2, the robust search's box proxy, is a point)
        gone = inside & ((hit.code == 1) | (hit.code == 3))
        failed = failed | gone
        inside = inside & ~gone
        surface = fetch(glass, hit.direction)[0]
        surface = surface / jnp.linalg.norm(surface, axis=1, keepdims=True)
        out, cos_out, total = _leave(ray, surface, eta)
        leaves = inside & ~total
        weight = jnp.where(leaves, weight * (1.0 - reflectance(cos_out)), weight)
        start = jnp.where(inside[:, None], hit.direction, start)
        ray = jnp.where(inside[:, None], out, ray)
        inside = inside & total
    trapped = inside
    exit_point = centre + start
    found = lookup(method.environment, environment, exit_point - probe, ray, (low, high))
    code = (
        jnp.where(found.code > 0, 1, 0) + jnp.where(failed, 4, 0) + jnp.where(trapped, 8, 0)
    ).astype(jnp.int32)
    return RefractLookup(
        found.direction, jnp.where(trapped, 0.0, weight), code, segments, exit_point, ray
    )
