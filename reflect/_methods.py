"""The lookups of thesis II and its baselines, in JAX (float64), each the mirror of its
GLSL function in ``reflect/glsl/`` (DESIGN.md "II."; conventions: docs/conventions.md).

Every position is relative to the reference point ``o`` the cube map was rendered
from. A shaded point ``x`` reflects along the unit direction ``R``; the ray is
``p(d) = x + R·d``. A method answers the direction from ``o`` in which to read the cube
map, and a fallback code (:data:`FALLBACKS`): where it cannot find the surface it
answers a documented direction, never NaN.

The residual is ``f(d) = 1 − |p(d)| / |p'(d)|``, with ``|p'|`` the distance the map
stores in direction ``p``: zero on the surface, positive in front of it.

**The fixed-point step, checked against the seed.** The booklet
(``seeds/000_56ae0bf5bf740740.txt``, thesis II, scanned) reads, after OCR repair,
``d₁ = d₀ + |r|·(1 − |p|/|p'|)`` with ``r`` the point that classical environment mapping
proposes (the map's point in direction ``R``: ``|r|`` is the distance stored there) and
``p`` the current guess; DESIGN.md gives the same. Checked against the geometry:

- it is a length update along the ray whose fixed points are exactly the roots of ``f``
  (``|r| > 0``), and it moves forward in front of the surface (``f > 0``) and back
  behind it: the sign is right;
- for a ray through ``o`` (``x = 0``) every guess looks up the same direction, so
  ``|p'| = |r|`` and one step gives ``d = |r|``, the exact hit;
- near the root ``g(d) = d + |r|·f(d)`` has ``g' = 1 − (|r|/|p|)(∂|p|/∂d − ∂|p'|/∂d)``:
  it converges where the environment, seen from ``o``, is nearly a sphere around ``o``
  and ``R`` nearly radial (small reflectors near the reference point), and slowly or
  not at all for grazing rays far from ``o``. The measured errors against reflector size
  (the report's study) show exactly this.

The booklet does not say which ``d₀`` it starts from. We start from the point on the ray
at the classical point's distance from ``o``, ``|p(d₀)| = |r|``
(``d₀ = −x·R + sqrt((x·R)² − |x|² + |r|²)``): exact when the environment is a sphere
around ``o``, and the classical guess itself for ``x = 0``.

**The secant step** (thesis, booklet and DESIGN.md agree) between guesses ``l`` and
``p``: ``d_new = d_p + (d_l − d_p)·f_p / (f_p − f_l)``, the line through both residuals.
We take ``l = d₀`` and ``p`` = one fixed-point step from it, then keep the two newest.

**The robust variant** (GPU Gems 3, ch. 17, Umenhoffer, Patow and Szirmay-Kalos 2007): a
linear search at ``steps`` equal intervals of ``[0, 1.05·d_box]`` (``d_box``: where the
ray leaves the room's box, beyond which nothing is) finds the first interval where ``f``
changes sign from positive to not, then regula falsi keeps the bracket. On a plane ``f``
is linear in ``d``, so one step inside a bracket on one face is exact.

**Baselines.** Classical environment mapping looks up ``R``. The parallax-corrected cube
map (Lagarde and Zanuttini 2012) intersects the ray with a box proxy (the room) and
looks up the hit.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jax import Array, lax

from ._environment import Environment, fetch
from ._knobs import METHODS, Method, fetches

__all__ = [
    "FALLBACKS",
    "METHODS",
    "Lookup",
    "Method",
    "counted_lookup",
    "fetches",
    "lookup",
]

#: Fallback codes: what a method answered where it could not find the surface.
FALLBACKS = {
    0: "found",
    1: "miss: a looked-up distance was not finite or not positive; answered R (classical)",
    2: "no bracket: the linear search found no sign change; answered the box proxy",
    3: "outside the box: the shaded point is outside the proxy; answered R (classical)",
}
#: Residual differences below this are a flat secant: the step keeps its last guess.
FLAT_SECANT = 1e-9
#: The robust search runs this far past the room's box (a factor on the exit distance):
#: its last point lies behind every wall the map stores, even after texel sampling, so
#: a ray that reaches the room's wall always brackets it.
SEARCH_OVERSHOOT = 1.05
#: Points nearer the reference point than this (metres) are looked up along R.
NEAR_ORIGIN = 1e-9


class Lookup(NamedTuple):
    """A method's answer per ray: the direction from ``o`` to read, the ray parameter it
    settled on (``inf`` for classical), and the fallback code."""

    direction: Array  # (N, 3)
    d: Array  # (N,)
    code: Array  # (N,) int32


def _distance(environment: Environment, directions: Array) -> Array:
    return fetch(environment, directions)[1]


def _usable(distance: Array) -> Array:
    return jnp.isfinite(distance) & (distance > 0)


def box_exit(x: Array, r: Array, low: Array, high: Array) -> tuple[Array, Array]:
    """Where ``x + r·d`` leaves the box ``[low, high]`` (relative to ``o``), and whether
    ``x`` is inside it."""
    safe = jnp.where(jnp.abs(r) < 1e-300, 1e-300, r)
    t1, t2 = (low - x) / safe, (high - x) / safe
    d = jnp.min(jnp.maximum(t1, t2), axis=1)
    inside = jnp.all((x > low) & (x < high), axis=1)
    return d, inside


def _residual(environment: Environment, x: Array, r: Array, d: Array) -> tuple[Array, Array]:
    p = x + r * d[:, None]
    length = jnp.linalg.norm(p, axis=1)
    p = jnp.where(length[:, None] < NEAR_ORIGIN, r, p)
    stored = _distance(environment, p)
    ok = _usable(stored)
    return jnp.where(ok, 1.0 - length / jnp.where(ok, stored, 1.0), 0.0), ok


def _start(environment: Environment, x: Array, r: Array) -> tuple[Array, Array, Array]:
    """``|r|`` and the start ``d₀`` with ``|p(d₀)| = |r|`` (the closest approach to ``o``
    where the ray never reaches that distance), and whether ``|r|`` was usable."""
    classical = _distance(environment, r)
    ok = _usable(classical)
    radius = jnp.where(ok, classical, 1.0)
    b = jnp.sum(x * r, axis=1)
    disc = b * b - jnp.sum(x * x, axis=1) + radius * radius
    d0 = jnp.maximum(-b + jnp.sqrt(jnp.maximum(disc, 0.0)), 0.0)
    return radius, d0, ok


def _found(x: Array, r: Array, d: Array, ok: Array) -> Lookup:
    ok = ok & jnp.isfinite(d)
    p = x + r * jnp.where(ok, d, 0.0)[:, None]
    near = jnp.linalg.norm(p, axis=1) < NEAR_ORIGIN
    direction = jnp.where((ok & ~near)[:, None], p, r)
    return Lookup(direction, jnp.where(ok, d, jnp.inf), jnp.where(ok, 0, 1).astype(jnp.int32))


def lookup(
    method: Method,
    environment: Environment,
    x: Array,
    r: Array,
    box: tuple[Array, Array],
) -> Lookup:
    """``method``'s lookup for shaded points ``x`` ``(N, 3)`` and unit reflection
    directions ``r`` ``(N, 3)``, both relative to the reference point; ``box`` is the
    room's ``(low, high)`` relative to it (the proxy, and the robust search's bound)."""
    return counted_lookup(method.name, environment, x, r, box, method.iterations, method.steps)


def counted_lookup(
    name: str,
    environment: Environment,
    x: Array,
    r: Array,
    box: tuple[Array, Array],
    iterations: int | Array,
    steps: int | Array = 0,
) -> Lookup:
    """:func:`lookup` of the method ``name`` with its counts as values that may be traced
    inside ``jit`` (each loop is a ``lax.fori_loop``, step for step the GLSL's ``for``): one
    compiled program serves every count of a method (issue 27). Counts outside the
    grammar's ranges are the caller's to refuse (:class:`Method` does)."""
    low, high = box
    n = x.shape[0]
    if name == "classical":
        return Lookup(r, jnp.full(n, jnp.inf), jnp.zeros(n, jnp.int32))
    if name == "box":
        d, inside = box_exit(x, r, low, high)
        ok = inside & jnp.isfinite(d)
        found = _found(x, r, d, ok)
        return found._replace(code=jnp.where(ok, 0, 3).astype(jnp.int32))
    count = jnp.asarray(iterations, jnp.int32)
    if name == "robust":
        return _robust(environment, x, r, low, high, jnp.asarray(steps, jnp.int32), count)
    radius, d, ok = _start(environment, x, r)
    if name == "guarded":  # the fixed point, then regula falsi in a bracket
        return _guarded(environment, x, r, radius, d, ok, count)
    if name == "fixed_point":

        def step(_: Array, carry: tuple[Array, Array]) -> tuple[Array, Array]:
            d, ok = carry
            f, usable = _residual(environment, x, r, d)
            return jnp.maximum(d + radius * f, 0.0), ok & usable

        d, ok = lax.fori_loop(0, count, step, (d, ok))
        return _found(x, r, d, ok)
    if name != "secant":
        raise ValueError(f"unknown method {name!r}")
    # secant: l = d0, p = one fixed-point step from it, then the two newest
    f_l, usable = _residual(environment, x, r, d)
    ok &= usable
    d_l, d_p = d, jnp.maximum(d + radius * f_l, 0.0)
    f_p, usable = _residual(environment, x, r, d_p)
    ok &= usable

    def secant(i: Array, carry: tuple[Array, ...]) -> tuple[Array, ...]:
        d_l, f_l, d_p, f_p, ok = carry
        slope = f_p - f_l
        flat = jnp.abs(slope) < FLAT_SECANT
        d_new = jnp.where(flat, d_p, d_p + (d_l - d_p) * f_p / jnp.where(flat, 1.0, slope))
        d_l, f_l, d_p = d_p, f_p, jnp.maximum(d_new, 0.0)
        f_p, ok = lax.cond(
            i + 1 < count, lambda: _read_on(environment, x, r, d_p, ok), lambda: (f_p, ok)
        )
        return d_l, f_l, d_p, f_p, ok

    _, _, d_p, _, ok = lax.fori_loop(0, count, secant, (d_l, f_l, d_p, f_p, ok))
    return _found(x, r, d_p, ok)


def _read_on(
    environment: Environment, x: Array, r: Array, d: Array, ok: Array
) -> tuple[Array, Array]:
    """The residual at ``d`` and ``ok`` with its read's usability folded in."""
    f, usable = _residual(environment, x, r, d)
    return f, ok & usable


def _guarded(
    environment: Environment,
    x: Array,
    r: Array,
    radius: Array,
    d: Array,
    ok: Array,
    count: Array,
) -> Lookup:
    """Fixed-point steps until two iterates' residuals change sign, then regula falsi
    inside that bracket (the GLSL's ``sf_reflect_guarded``, step for step)."""
    zero = jnp.zeros_like(d)
    # fixed_point:0 reads no residual
    f, ok = lax.cond(count > 0, lambda: _read_on(environment, x, r, d, ok), lambda: (zero, ok))
    bracketed = jnp.zeros(d.shape, bool)

    def update(
        nxt: Array, carry: tuple[Array, ...]
    ) -> tuple[Array, ...]:  # the read at nxt, and the bracket it gives
        d, f, ok, bracketed, a, f_a, b, f_b = carry
        f_next, ok = _read_on(environment, x, r, nxt, ok)
        front = f_next > 0
        opened = ~bracketed & ((f > 0) != front)
        inside_a = bracketed & front  # the new point replaces a
        inside_b = bracketed & ~front  # … or b
        first_front = opened & (f > 0)  # d in front, nxt behind
        a = jnp.where(inside_a, nxt, jnp.where(opened, jnp.where(first_front, d, nxt), a))
        f_a = jnp.where(inside_a, f_next, jnp.where(opened, jnp.where(first_front, f, f_next), f_a))
        b = jnp.where(inside_b, nxt, jnp.where(opened, jnp.where(first_front, nxt, d), b))
        f_b = jnp.where(inside_b, f_next, jnp.where(opened, jnp.where(first_front, f_next, f), f_b))
        return d, f_next, ok, bracketed | opened, a, f_a, b, f_b

    def step(i: Array, carry: tuple[Array, ...]) -> tuple[Array, ...]:
        d, f, _, bracketed, a, f_a, b, f_b = carry
        slope = f_a - f_b
        flat = jnp.abs(slope) < FLAT_SECANT
        falsi = jnp.where(flat, b, a + (b - a) * f_a / jnp.where(flat, 1.0, slope))
        nxt = jnp.where(bracketed, falsi, jnp.maximum(d + radius * f, 0.0))
        carry = lax.cond(i + 1 < count, update, lambda _, c: c, nxt, carry)
        return (nxt, *carry[1:])

    carry = (d, f, ok, bracketed, zero, zero, zero, zero)
    d, _, ok, *_ = lax.fori_loop(0, count, step, carry)
    return _found(x, r, d, ok)


def _robust(
    environment: Environment,
    x: Array,
    r: Array,
    low: Array,
    high: Array,
    steps: Array,
    count: Array,
) -> Lookup:
    """The linear search for the first sign change, then regula falsi in it (the GLSL's
    ``sf_reflect_robust``: point ``i`` of ``steps`` at ``span·(i/steps)``)."""
    far, inside = box_exit(x, r, low, high)
    far = jnp.where(inside & jnp.isfinite(far), far, 0.0)
    span = far * SEARCH_OVERSHOOT
    zero = jnp.zeros_like(far)
    f_a, ok_a = _residual(environment, x, r, zero)
    bracketed = jnp.zeros(far.shape, bool)

    def search(i: Array, carry: tuple[Array, ...]) -> tuple[Array, ...]:
        a, f_a, ok_a, b, f_b, bracketed = carry
        point = span * (i.astype(span.dtype) / steps.astype(span.dtype))
        f, ok = _residual(environment, x, r, point)
        crossing = ~bracketed & ok_a & ok & (f_a > 0) & (f <= 0)
        going = ~bracketed & ~crossing  # still searching: the new point is the next a
        b = jnp.where(bracketed, b, point)
        f_b = jnp.where(bracketed, f_b, f)
        a = jnp.where(going, point, a)
        f_a = jnp.where(going, f, f_a)
        ok_a = jnp.where(going, ok, ok_a)
        return a, f_a, ok_a, b, f_b, bracketed | crossing

    carry = (zero, f_a, ok_a, zero, zero, bracketed)
    a, f_a, _, b, f_b, bracketed = lax.fori_loop(1, steps + 1, search, carry)
    bracketed &= inside

    def falsi(i: Array, carry: tuple[Array, ...]) -> tuple[Array, ...]:
        a, f_a, b, f_b, d, ok = carry
        slope = f_a - f_b
        flat = jnp.abs(slope) < FLAT_SECANT
        d = jnp.where(flat, b, a + (b - a) * f_a / jnp.where(flat, 1.0, slope))

        def narrow(c: tuple[Array, ...]) -> tuple[Array, ...]:
            a, f_a, b, f_b, ok = c
            f_d, usable = _residual(environment, x, r, d)
            front = f_d > 0
            return (
                jnp.where(front, d, a),
                jnp.where(front, f_d, f_a),
                jnp.where(front, b, d),
                jnp.where(front, f_b, f_d),
                ok & (usable | ~bracketed),
            )

        a, f_a, b, f_b, ok = lax.cond(i + 1 < count, narrow, lambda c: c, (a, f_a, b, f_b, ok))
        return a, f_a, b, f_b, d, ok

    ok = jnp.ones_like(bracketed)
    _, _, _, _, d, ok = lax.fori_loop(0, count, falsi, (a, f_a, b, f_b, b, ok))
    found = _found(x, r, d, ok)
    proxy = x + r * far[:, None]
    direction = jnp.where(bracketed[:, None], found.direction, jnp.where(inside[:, None], proxy, r))
    code = jnp.where(bracketed, found.code, jnp.where(inside, 2, 3)).astype(jnp.int32)
    return Lookup(direction, jnp.where(bracketed, found.d, far), code)
