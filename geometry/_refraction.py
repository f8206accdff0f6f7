"""Exact paths of rays through a glass sphere or box (issue 29's reference, first step).

A ray that meets the glass splits at the entry: the reflected ray (weight ``R``) and the
refracted one (weight ``T``), by Snell's law and the exact dielectric Fresnel of
:func:`fresnel.dielectric_fresnel`. Inside, the refracted ray meets the surface again:
past the critical angle it is totally reflected and goes on; otherwise it leaves with
the exit's transmittance. The partial reflection at a non-total exit (a few per cent
that stay inside and leave later) is not followed: its weight is returned as
``internal``, so what the path leaves out is stated, not hidden. At most
``max_internal`` total internal reflections are followed; a ray still inside after them
is ``trapped`` (it never leaves in the result), as is one that finds no far side
(round-off at a box's edge).

Snell's law in vector form (Glassner, *An Introduction to Ray Tracing*, 1989, §4; pbrt-v4
§9.3): for a unit direction ``d``, the unit normal ``m`` on the side the ray comes from
(``m · d < 0``), ``c = −m · d`` and ``eta = n_t / n_i``,

    t = d / η + (c / η − c_t) m,    c_t = sqrt(1 − (1 − c²) / η²).

The Fresnel weights are carried per polarisation, s and p apart, each a product over the
path's interfaces: exact where every interface of the path has the same plane of
incidence (a sphere: every plane holds the centre; a slab's parallel faces), and the
usual approximation where it turns (a box's adjacent faces). ``weight`` is their mean.
Dispersion is three calls, one ``eta`` per channel. Everything in float64 under
:func:`fresnel.float64`.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jax import Array
from jax.typing import ArrayLike

from shadefit.fresnel import dielectric_fresnel

from ._glass import GlassBox, GlassSphere
from ._rays import Hit, intersect_box, intersect_sphere

__all__ = [
    "GlassPath",
    "glass_hit",
    "refract",
    "trace_glass",
]

#: A ray leaving a surface starts this far (metres, along its direction) beyond it.
SURFACE_OFFSET = 1e-9
#: Total internal reflections followed at most (the count is bounded, never the input's).
MAX_INTERNAL = 64


class GlassPath(NamedTuple):
    """Where the rays go after the glass (every field ``(...)`` or ``(..., 3)``)."""

    entered: Array  # bool: the ray met the glass (else every weight below is 0 or 1)
    reflected_direction: Array  # the external reflection's direction
    reflected_s: Array  # its reflectance, s and p
    reflected_p: Array
    exit_point: Array  # where the transmitted ray leaves (the ray's origin on a miss)
    exit_direction: Array  # its direction (the ray's own on a miss)
    transmitted_s: Array  # the product of the transmittances and total reflections
    transmitted_p: Array
    internal: Array  # the partial internal reflection at the exit, not followed
    bounces: Array  # int: total internal reflections on the way
    trapped: Array  # bool: still inside after max_internal total reflections

    @property
    def reflectance(self) -> Array:
        return (self.reflected_s + self.reflected_p) / 2

    @property
    def transmittance(self) -> Array:
        return (self.transmitted_s + self.transmitted_p) / 2


def _dot(a: Array, b: Array) -> Array:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def refract(direction: ArrayLike, normal: ArrayLike, eta: ArrayLike) -> tuple[Array, Array]:
    """``(t, total)``: the refracted unit direction of the unit ``direction`` at a
    surface of unit ``normal`` facing the ray (``normal · direction ≤ 0``) and relative
    index ``eta``, and where the light is totally reflected (there ``t`` is the mirror
    direction)."""
    d, m = jnp.asarray(direction), jnp.asarray(normal)
    eta = jnp.asarray(eta)
    c = jnp.clip(-_dot(m, d), 0.0, 1.0)
    ct2 = 1.0 - (1.0 - c * c) / (eta * eta)
    total = ct2 <= 0
    ct = jnp.sqrt(jnp.where(total, 0.0, ct2))
    t = d / eta[..., None] + (c / eta - ct)[..., None] * m
    t = t / jnp.sqrt(_dot(t, t))[..., None]
    mirror = d + 2.0 * c[..., None] * m
    return jnp.where(total[..., None], mirror, t), total


def glass_hit(glass: GlassSphere | GlassBox, origin: ArrayLike, direction: ArrayLike) -> Hit:
    """The nearest hit of the rays with the glass's surface, from outside or inside; the
    normal faces out of the glass."""
    return _intersect(glass, jnp.asarray(origin), jnp.asarray(direction))


def _intersect(glass: GlassSphere | GlassBox, origin: Array, direction: Array) -> Hit:
    if isinstance(glass, GlassSphere):
        return intersect_sphere(
            origin, direction, jnp.asarray(glass.centre), jnp.asarray(glass.radius)
        )
    return intersect_box(origin, direction, jnp.asarray(glass.low), jnp.asarray(glass.high))


def trace_glass(
    glass: GlassSphere | GlassBox,
    origin: ArrayLike,
    direction: ArrayLike,
    eta: ArrayLike,
    max_internal: int = 8,
) -> GlassPath:
    """The path of rays ``origin, direction`` (``(..., 3)``, direction unit) through
    ``glass`` of index ``eta`` relative to the room (module docstring); ``eta > 1``."""
    if not 0 <= max_internal <= MAX_INTERNAL:
        raise ValueError(f"max_internal must be 0 to {MAX_INTERNAL}, got {max_internal}")
    o, d = jnp.asarray(origin), jnp.asarray(direction)
    eta = jnp.broadcast_to(jnp.asarray(eta, o.dtype), o.shape[:-1])
    first = _intersect(glass, o, d)
    # A ray starting inside the glass is not this function's case: its first hit is the
    # far side seen from within; entered then says False and nothing is changed.
    entering = first.hit & (_dot(first.normal, d) < 0)
    p = o + jnp.where(entering, first.t, 0.0)[..., None] * d
    m = first.normal
    c = jnp.clip(-_dot(m, d), 0.0, 1.0)
    outer = dielectric_fresnel(c, eta)
    reflected = d + 2.0 * c[..., None] * m
    inside, _ = refract(d, m, eta)
    ws, wp = outer.ts, outer.tp
    alive = entering
    exit_point, exit_direction = o, d
    internal = jnp.zeros_like(c)
    lost = jnp.zeros(c.shape, bool)
    bounces = jnp.zeros(c.shape, jnp.int32)
    origin_inside = p + SURFACE_OFFSET * inside
    ray = inside
    for _ in range(max_internal + 1):
        hit = _intersect(glass, origin_inside, ray)
        q = origin_inside + jnp.where(hit.hit, hit.t, 0.0)[..., None] * ray
        n_out = hit.normal
        c_in = jnp.clip(_dot(n_out, ray), 0.0, 1.0)
        f = dielectric_fresnel(c_in, 1.0 / eta)
        out, total = refract(ray, -n_out, 1.0 / eta)
        leaving = alive & hit.hit & ~total
        exit_point = jnp.where(leaving[..., None], q, exit_point)
        exit_direction = jnp.where(leaving[..., None], out, exit_direction)
        ws = jnp.where(leaving, ws * f.ts, ws)
        wp = jnp.where(leaving, wp * f.tp, wp)
        internal = jnp.where(leaving, f.reflectance, internal)
        bouncing = alive & hit.hit & total
        lost = lost | (alive & ~hit.hit)  # a closed surface always has a far side
        bounces = bounces + bouncing.astype(jnp.int32)
        mirror = ray - 2.0 * c_in[..., None] * n_out
        ray = jnp.where(bouncing[..., None], mirror, ray)
        origin_inside = jnp.where(bouncing[..., None], q + SURFACE_OFFSET * mirror, origin_inside)
        alive = bouncing
    trapped = alive | lost
    miss = ~entering
    return GlassPath(
        entered=entering,
        reflected_direction=jnp.where(miss[..., None], d, reflected),
        reflected_s=jnp.where(miss, 0.0, outer.rs),
        reflected_p=jnp.where(miss, 0.0, outer.rp),
        exit_point=jnp.where(miss[..., None], o, exit_point),
        exit_direction=jnp.where(miss[..., None], d, exit_direction),
        transmitted_s=jnp.where(miss, 1.0, jnp.where(trapped, 0.0, ws)),
        transmitted_p=jnp.where(miss, 1.0, jnp.where(trapped, 0.0, wp)),
        internal=jnp.where(miss, 0.0, internal),
        bounces=bounces,
        trapped=trapped,
    )
