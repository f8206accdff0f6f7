"""The random numbers of thesis IV's light paths and of the path-traced reference:
points on lights, cosine-weighted and uniform directions, two-sided normals. One
``numpy.random.Generator`` drives each, so a seed repeats a run exactly."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._scene import Emitters

__all__ = ["cosine_directions", "face_towards", "sample_emitters", "uniform_directions"]

F64 = NDArray[np.float64]


def _frame(n: F64) -> tuple[F64, F64]:
    """Two unit tangents completing each unit normal ``(N, 3)`` (Duff et al. 2017)."""
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return t, s


def cosine_directions(n: F64, rng: np.random.Generator) -> F64:
    """Unit directions about each unit normal ``(N, 3)`` with density cos θ / π."""
    u1, u2 = rng.random(len(n)), rng.random(len(n))
    r, phi = np.sqrt(u1), 2 * np.pi * u2
    z = np.sqrt(np.maximum(0.0, 1 - u1))
    t, s = _frame(n)
    return (r * np.cos(phi))[:, None] * t + (r * np.sin(phi))[:, None] * s + z[:, None] * n


def uniform_directions(count: int, rng: np.random.Generator) -> F64:
    """Unit directions uniform over the sphere."""
    z = 1 - 2 * rng.random(count)
    phi = 2 * np.pi * rng.random(count)
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def face_towards(n: F64, d: F64) -> F64:
    """Each normal flipped to the side the direction ``d`` arrives from (two-sided
    surfaces: ``n · d ≤ 0`` after)."""
    return np.where((np.einsum("ij,ij->i", n, d) > 0)[:, None], -n, n)


def sample_emitters(
    emitters: Emitters, count: int, rng: np.random.Generator
) -> tuple[NDArray[np.int64], F64, F64, F64]:
    """``count`` light samples: the light chosen (by :attr:`Emitters.choice`), a point
    uniform on it, its emitting normal (zero for a point light), and its power divided
    by the probability of choosing it."""
    choice = emitters.choice
    light = rng.choice(len(choice), size=count, p=choice)
    u, v = rng.random(count), rng.random(count)
    triangle = emitters.kind[light] == 2
    # A triangle's uniform point: fold the unit square's upper half back.
    fold = triangle & (u + v > 1)
    u, v = np.where(fold, 1 - u, u), np.where(fold, 1 - v, v)
    point = (
        emitters.corner[light]
        + u[:, None] * emitters.edge_u[light]
        + v[:, None] * emitters.edge_v[light]
    )
    power = emitters.power[light] / choice[light][:, None]
    return light, point, emitters.normal[light], power
