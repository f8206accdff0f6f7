"""Sample rays of a reflector and every method's errors against the exact ray trace
(DESIGN.md "II.", "Errors").

The samples are the reflector's pixels of a camera image traced exactly (or points drawn
on a sphere around the reference point, for the studies): shaded point ``x``, normal,
the unit reflection direction ``R`` of the eye ray. The reference traces ``x + R·t``
through the environment (the scene without its reflectors: the cube map stores the
environment alone, so inter-reflections are out of both) and records the hit point,
shape and radiance.

The errors of a lookup direction ``u`` (from the reference point ``o``):

- ``angle``: between ``u`` and the reference hit seen from ``o`` (degrees): 0 when the
  method reads the right texel direction, whatever the resolution;
- ``wrong_surface``: the shape the map shows in direction ``u`` is not the one the ray
  hits (over all samples, and over those whose hit the reference point sees);
- ``radiance``: what the map shows in ``u`` against the hit's radiance (RMSE over
  channels and samples, and the largest channel difference).

``hidden`` marks reference hits that ``o`` cannot see (another surface lies between):
no lookup can find those, which is what the method cannot do, not how well it searches.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from numpy.typing import NDArray

from shadefit import geometry
from shadefit.data.memo import memoised
from shadefit.fresnel import float64

from ._environment import CubeMap, Environment, fetch, padded
from ._methods import FALLBACKS, Lookup, Method, counted_lookup

__all__ = [
    "HIDDEN_TOLERANCE",
    "MetricSet",
    "Samples",
    "camera_samples",
    "evaluate",
    "metrics",
    "read",
    "reference",
    "sphere_samples",
]

F64 = NDArray[np.float64]
#: A reference hit is seen from the reference point when the ray from there reaches it
#: within this fraction of its distance.
HIDDEN_TOLERANCE = 1e-6
#: Sample counts are padded to a multiple of this, so that reflectors share compilations.
PAD = 4096
#: The subpackages whose code computes thesis II's references and lookups (the keys of
#: :func:`shadefit.data.memo.memoised`).
REFLECT_CODE = ("reflect", "geometry", "fresnel")
#: Shaded points start their reflected ray this far (metres) off the surface.
RAY_OFFSET = 1e-7


@dataclass(frozen=True)
class Samples:
    """Reflected rays and their exact hits (world coordinates, float64)."""

    x: F64  # (N, 3) shaded points
    r: F64  # (N, 3) unit reflection directions
    normal: F64  # (N, 3)
    cos_theta: F64  # (N,) the incidence cosine (for Fresnel)
    pixel: NDArray[np.int64]  # (N,) flat camera pixel index, or −1
    hit: F64  # (N, 3) the reference hit point
    hit_shape: NDArray[np.int32]  # (N,)
    hit_radiance: F64  # (N, 3)
    hidden: NDArray[np.bool_]  # (N,) the hit is not visible from the reference point

    def __len__(self) -> int:
        return len(self.x)

    def subset(self, index: NDArray[Any] | slice) -> Samples:
        """The samples at ``index`` (a mask, indices or a slice)."""
        return Samples(*(np.asarray(getattr(self, f.name))[index] for f in fields(self)))


def reference(
    environment: geometry.CompiledScene,
    origin: F64,
    x: F64,
    r: F64,
    normal: F64,
    cos_theta: F64,
    pixel: NDArray[np.int64],
) -> Samples:
    """Trace every reflected ray through ``environment`` and check which hits the
    reference point ``origin`` sees (kept by :mod:`shadefit.data.memo`)."""
    o, xs, rs, ns, cos = (np.asarray(a, np.float64) for a in (origin, x, r, normal, cos_theta))
    pixels = np.asarray(pixel, np.int64)
    return memoised(
        "reflect.reference",
        (environment, o, xs, rs, ns, cos, pixels),
        lambda: _reference(environment, o, xs, rs, ns, cos, pixels),
        code=REFLECT_CODE,
    )


def _reference(
    environment: geometry.CompiledScene,
    origin: F64,
    x: F64,
    r: F64,
    normal: F64,
    cos_theta: F64,
    pixel: NDArray[np.int64],
) -> Samples:
    hit = geometry.trace(environment, x + RAY_OFFSET * normal, r)
    seen_from = hit.point - origin
    distance = np.linalg.norm(seen_from, axis=1)
    back = geometry.trace(environment, origin, seen_from / np.maximum(distance, 1e-300)[:, None])
    hidden = ~(np.abs(back.t - distance) <= HIDDEN_TOLERANCE * np.maximum(distance, 1.0))
    return Samples(x, r, normal, cos_theta, pixel, hit.point, hit.shape, hit.radiance, hidden)


def camera_samples(
    environment: geometry.CompiledScene,
    origin: F64,
    image: geometry.Images,
    eye: F64,
    shape: int,
) -> Samples:
    """The pixels of ``image`` (a traced camera view) that see shape ``shape``."""
    mask = image.shape.reshape(-1) == shape
    pixel = np.flatnonzero(mask)
    x = image.position.reshape(-1, 3)[mask]
    n = image.normal.reshape(-1, 3)[mask]
    v = x - eye
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cos_theta = np.clip(-np.sum(v * n, axis=1), 0.0, 1.0)
    r = v + 2.0 * cos_theta[:, None] * n
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    return reference(environment, origin, x, r, n, cos_theta, pixel)


def sphere_samples(
    environment: geometry.CompiledScene,
    origin: F64,
    centre: F64,
    radius: float,
    count: int,
    seed: int,
    room: tuple[F64, F64],
) -> Samples:
    """``count`` points drawn uniformly on a sphere (``centre``, ``radius``) inside the
    room, each reflecting a direction drawn uniformly over its outer hemisphere (a
    reflector of that size, seen from everywhere; seeded)."""
    rng = np.random.default_rng(seed)
    n = rng.normal(size=(4 * count, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    x = centre + radius * n
    low, high = room
    inside = np.all((x > low + 1e-6) & (x < high - 1e-6), axis=1)
    n, x = n[inside][:count], x[inside][:count]
    r = rng.normal(size=n.shape)
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    r *= np.sign(np.sum(r * n, axis=1, keepdims=True) + 1e-300)
    cos_theta = np.sum(r * n, axis=1)
    return reference(environment, origin, x, r, n, cos_theta, np.full(len(x), -1))


@partial(jax.jit, static_argnames=("name",))
def _lookup(
    name: str,
    counts: tuple[jax.Array, jax.Array],
    environment: Environment,
    x: jax.Array,
    r: jax.Array,
    box: Any,
) -> tuple[Lookup, tuple[jax.Array, jax.Array, jax.Array]]:
    """One method's lookup and what it reads, compiled once per method ``name``: its
    ``counts`` (iterations, steps) are traced, so every count shares the program."""
    found = counted_lookup(name, environment, x, r, box, *counts)
    return found, fetch(environment, found.direction)


#: :func:`fetch` compiled (its eager steps compiled one by one for every sample count).
_fetch = jax.jit(fetch)


def _counts(method: Method) -> tuple[jax.Array, jax.Array]:
    return jnp.asarray(method.iterations, jnp.int32), jnp.asarray(method.steps, jnp.int32)


class Found(NamedTuple):
    """A :class:`Lookup` as NumPy arrays, with what the environment shows in its
    direction: the point (world: ``o + û·|stored|``; ``o`` where nothing is stored), the
    radiance and the shape id."""

    direction: F64
    d: F64
    code: NDArray[np.int32]
    point: F64
    radiance: F64
    shape: NDArray[np.int32]


def _shown(
    origin: F64, direction: F64, reads: tuple[Any, Any, Any], n: int
) -> tuple[F64, F64, NDArray[np.int32]]:
    radiance, stored, shape = (np.asarray(a)[:n] for a in reads)
    unit = direction / np.linalg.norm(direction, axis=1, keepdims=True)
    point = origin + unit * np.where(np.isfinite(stored), stored, 0.0)[:, None]
    return point, radiance, shape.astype(np.int32)


def read(
    environment: Environment, origin: F64, directions: F64
) -> tuple[F64, F64, NDArray[np.int32]]:
    """What the environment shows in each of ``directions`` ``(N, 3)`` from ``origin``:
    the point (world), its radiance and shape id, as NumPy arrays (for lookups made
    elsewhere, such as the GPU's)."""
    directions = np.asarray(directions, np.float64)
    origin = np.asarray(origin, np.float64)

    def compute() -> tuple[F64, F64, NDArray[np.int32]]:
        n = len(directions)
        size = -(-max(n, 1) // PAD) * PAD  # one compilation for every reflector
        padded_directions = np.zeros((size, 3))
        padded_directions[:] = directions[0] if n else (0.0, 0.0, 1.0)
        padded_directions[:n] = directions
        with float64():
            reads = _fetch(environment, jnp.asarray(padded_directions))
            return _shown(origin, directions, reads, n)

    return memoised("reflect.read", (environment, origin, directions), compute, code=REFLECT_CODE)


def evaluate(
    method: Method,
    environment: Environment,
    samples: Samples,
    origin: F64,
    room: tuple[F64, F64],
) -> Found:
    """``method``'s lookup of every sample (relative to ``origin``), with what the
    environment shows there, as NumPy arrays (kept by :mod:`shadefit.data.memo`)."""
    origin = np.asarray(origin, np.float64)
    box = (np.asarray(room[0], np.float64), np.asarray(room[1], np.float64))
    return memoised(
        "reflect.evaluate",
        (method, environment, samples, origin, box),
        lambda: _evaluate(method, environment, samples, origin, box),
        code=REFLECT_CODE,
    )


def _evaluate(
    method: Method,
    environment: Environment,
    samples: Samples,
    origin: F64,
    room: tuple[F64, F64],
) -> Found:
    n = len(samples)
    size = -(-max(n, 1) // PAD) * PAD  # one compilation per method for every reflector
    x = np.zeros((size, 3))
    r = np.zeros((size, 3))
    x[:] = samples.x[0] - origin if n else 0.0
    r[:] = samples.r[0] if n else (0.0, 0.0, 1.0)
    x[:n], r[:n] = samples.x - origin, samples.r
    with float64():
        box = (jnp.asarray(room[0] - origin), jnp.asarray(room[1] - origin))
        # A cube map in its bucket's arrays: one compilation for every map of the bucket.
        compiled = padded(environment) if isinstance(environment, CubeMap) else environment
        found, reads = _lookup(
            method.name, _counts(method), compiled, jnp.asarray(x), jnp.asarray(r), box
        )
        direction = np.asarray(found.direction)[:n]
        return Found(
            direction,
            np.asarray(found.d)[:n],
            np.asarray(found.code, np.int32)[:n],
            *_shown(origin, direction, reads, n),
        )


def angles_between(a: F64, b: F64) -> F64:
    """Degrees between the directions ``a`` and ``b`` ``(N, 3)`` (any lengths), accurate
    at small angles (atan2 of the cross and dot products, in float64)."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    return np.degrees(np.arctan2(cross, np.sum(a * b, axis=1)))


def angles(direction: F64, samples: Samples, origin: F64) -> F64:
    """Degrees between each lookup direction and the reference hit seen from ``origin``."""
    return angles_between(direction, samples.hit - origin)


#: The metrics a budget may bound, the first the one "most accurate" means.


@dataclass(frozen=True)
class MetricSet:
    """A method's errors over a set of samples."""

    median_angle: float
    p99_angle: float
    max_angle: float
    wrong_surface: float  # fraction of samples
    wrong_visible: float  # the same among samples whose hit the reference point sees
    radiance_rmse: float
    radiance_max: float
    fallbacks: dict[str, int]  # code name → count
    hidden: float  # fraction of samples whose hit the reference point cannot see

    def as_dict(self) -> dict[str, Any]:
        return {
            "median_angle": self.median_angle,
            "p99_angle": self.p99_angle,
            "max_angle": self.max_angle,
            "wrong_surface": self.wrong_surface,
            "wrong_surface_visible": self.wrong_visible,
            "radiance_rmse": self.radiance_rmse,
            "radiance_max": self.radiance_max,
            "fallbacks": dict(self.fallbacks),
            "hidden": self.hidden,
        }

    def budgeted(self) -> dict[str, float]:
        return {"p99_angle": self.p99_angle, "radiance_rmse": self.radiance_rmse}


FALLBACK_NAMES = {0: "found", 1: "miss", 2: "no_bracket", 3: "outside_box"}
assert set(FALLBACK_NAMES) == set(FALLBACKS)


def metrics(
    direction: F64,
    code: NDArray[np.int32],
    radiance: F64,
    shape: NDArray[np.int32],
    samples: Samples,
    origin: F64,
) -> MetricSet:
    """The errors of lookups ``direction`` (with fallback ``code``, and the ``radiance``
    and ``shape`` they read) against the samples' reference hits."""
    if len(samples) == 0:
        raise ValueError("no samples to measure")
    angle = angles(direction, samples, origin)
    difference = radiance - samples.hit_radiance
    wrong = shape != samples.hit_shape
    return MetricSet(
        median_angle=float(np.median(angle)),
        p99_angle=float(np.percentile(angle, 99)),
        max_angle=float(np.max(angle)),
        wrong_surface=float(np.mean(wrong)),
        wrong_visible=float(np.mean(wrong[~samples.hidden])) if np.any(~samples.hidden) else 0.0,
        radiance_rmse=float(np.sqrt(np.mean(difference**2))),
        radiance_max=float(np.max(np.abs(difference))),
        fallbacks={name: int(np.sum(code == c)) for c, name in FALLBACK_NAMES.items()},
        hidden=float(np.mean(samples.hidden)),
    )


def measure(
    method: Method,
    environment: Environment,
    samples: Samples,
    origin: F64,
    room: tuple[F64, F64],
) -> MetricSet:
    """:func:`evaluate` then :func:`metrics`."""
    found = evaluate(method, environment, samples, origin, room)
    return metrics(found.direction, found.code, found.radiance, found.shape, samples, origin)
