"""The exact reference of rays through a glass and a refraction method's errors against
it (issue 29; the method: :mod:`._refract`).

The reference is independent of the method: it traces each channel's ray through the
glass with :func:`geometry.trace_glass` (the glass's analytic surface, Snell's law, the
exact dielectric Fresnel per polarisation, total internal reflections followed up to
:data:`REFERENCE_INTERNAL`), and the reflected and exit rays through the room (the
scene without the glass, float64), where the method reads two cube maps and weighs
them by Schlick with F0 from n (or by the emitted Fresnel of the glass's ``[materials]``
entry). The errors of a method, per channel and pooled:

- ``p99_angle``: the 99th percentile of the angle, seen from the room map's reference
  point, between the direction the method reads and the exit ray's true hit (degrees),
  over the rays the reference lets out;
- ``radiance_rmse``: the pixel's colour (reflection plus transmission) against the
  exact one, RMSE over channels and samples; ``transmitted_rmse`` the transmitted part;
  split into ``weights_rmse`` (the method's colour against its own reads weighted by
  the exact reflectance and transmittance) and ``lookup_rmse`` (those against the exact
  colour);
- ``internal``: the share of samples whose exact path is totally reflected inside at
  least once (in some channel), ``trapped`` the share the reference keeps inside.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from numpy.typing import NDArray

from shadefit import geometry
from shadefit.data.memo import memoised
from shadefit.fresnel import float64

from ._environment import Environment, fetch
from ._errors import REFLECT_CODE, angles_between
from ._methods import lookup
from ._refract import RefractLookup, RefractMethod, channel_reflectance, refract_lookup

__all__ = [
    "REFERENCE_INTERNAL",
    "GlassReference",
    "GlassSamples",
    "RefractMeasurement",
    "RefractMetrics",
    "glass_reference",
    "glass_samples",
    "refract_measure",
]

F64 = NDArray[np.float64]
#: Total internal reflections the reference follows (geometry.trace_glass's bound).
REFERENCE_INTERNAL = 16
#: Rays leaving a surface for the room start this far (metres) beyond it.
RAY_OFFSET = 1e-7


class GlassSamples(NamedTuple):
    """Camera rays that enter the glass: origin, unit direction, entry point and the
    outward normal there (``(N, 3)`` each), and each one's index among the rays given
    (a camera's pixel)."""

    origin: F64
    view: F64
    x: F64
    normal: F64
    pixel: NDArray[np.int64]

    def subset(self, keep: NDArray[np.bool_] | slice) -> GlassSamples:
        return GlassSamples(
            self.origin[keep], self.view[keep], self.x[keep], self.normal[keep], self.pixel[keep]
        )

    def __len__(self) -> int:
        return len(self.x)


class GlassReference(NamedTuple):
    """The exact answer per sample and channel (``(N, 3)``: channel last; points and
    directions ``(N, 3, 3)``: sample, channel, xyz)."""

    reflectance: F64
    reflected: F64  # the reflected ray's hit radiance, RGB (one ray for all channels)
    transmittance: F64
    exit_point: F64
    exit_direction: F64
    hit: F64  # the exit ray's hit in the room
    transmitted: F64  # channel c of the radiance at hit c
    bounces: NDArray[np.int32]
    trapped: NDArray[np.bool_]
    internal: F64  # the partial reflection at the exit the reference does not follow

    @property
    def colour(self) -> F64:
        return self.reflectance * self.reflected + self.transmittance * self.transmitted


class RefractMetrics(NamedTuple):
    p99_angle: float
    max_angle: float
    radiance_rmse: float
    transmitted_rmse: float
    #: The colour RMSE split: the method's weights (Schlick, and 0 where it traps)
    #: against the exact ones on the same reads, and those reads weighted exactly
    #: against the exact colour (what the directions read cost).
    weights_rmse: float
    lookup_rmse: float
    internal: float
    trapped: float
    fallbacks: float  # share of (sample, channel) pairs with a nonzero code

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in self._asdict().items()}


class RefractMeasurement(NamedTuple):
    """A method measured: its errors, its answer per channel (R, G, B), and the colour
    (reflection plus transmission, ``(N, 3)``) it gives each sample."""

    metrics: RefractMetrics
    channels: list[RefractLookup]
    colour: F64


def glass_samples(
    glass: geometry.GlassSphere | geometry.GlassBox, origins: F64, directions: F64
) -> GlassSamples:
    """The rays ``origins, directions`` (``(N, 3)`` or ``(3,)`` origins) that meet the
    glass from outside, with their entry point and normal."""
    d = np.asarray(directions, np.float64)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(np.asarray(origins, np.float64), d.shape)
    with float64():
        hit = geometry.glass_hit(glass, o, d)
        t, normal, ok = np.asarray(hit.t), np.asarray(hit.normal), np.asarray(hit.hit)
    ok = ok & (np.sum(normal * d, axis=1) < 0)
    x = o[ok] + t[ok, None] * d[ok]
    return GlassSamples(np.array(o[ok]), d[ok], x, normal[ok], np.flatnonzero(ok))


def glass_reference(
    glass: geometry.GlassSphere | geometry.GlassBox,
    room: geometry.CompiledScene,
    samples: GlassSamples,
    etas: Sequence[float],
) -> GlassReference:
    """The exact paths of ``samples`` through ``glass`` with one index per channel
    (``etas``, RGB) and their hits in ``room`` (the scene without the glass)."""
    if len(etas) != 3 or not all(e > 1 for e in etas):
        raise ValueError(f"three channel indices above 1 (relative to the room), got {etas}")
    etas = tuple(float(e) for e in etas)
    return memoised(
        "reflect.glass_reference",
        (glass, room, samples, etas),
        lambda: _glass_reference(glass, room, samples, etas),
        code=REFLECT_CODE,
    )


def _glass_reference(
    glass: geometry.GlassSphere | geometry.GlassBox,
    room: geometry.CompiledScene,
    samples: GlassSamples,
    etas: Sequence[float],
) -> GlassReference:
    columns: dict[str, list[F64]] = {k: [] for k in GlassReference._fields if k != "reflected"}
    reflected_direction = None
    with float64():
        for channel, eta in enumerate(etas):
            path = geometry.trace_glass(
                glass, samples.origin, samples.view, eta, max_internal=REFERENCE_INTERNAL
            )
            exit_point = np.asarray(path.exit_point)
            exit_direction = np.asarray(path.exit_direction)
            start = exit_point + RAY_OFFSET * exit_direction
            hit = geometry.trace(room, start, exit_direction)
            columns["reflectance"].append(np.asarray(path.reflectance))
            columns["transmittance"].append(np.asarray(path.transmittance))
            columns["exit_point"].append(exit_point)
            columns["exit_direction"].append(exit_direction)
            columns["hit"].append(start + hit.t[:, None] * exit_direction)
            columns["transmitted"].append(hit.radiance[:, channel])
            columns["bounces"].append(np.asarray(path.bounces))
            columns["trapped"].append(np.asarray(path.trapped))
            columns["internal"].append(np.asarray(path.internal))
            reflected_direction = np.asarray(path.reflected_direction)
    assert reflected_direction is not None
    mirror = geometry.trace(room, samples.x + RAY_OFFSET * reflected_direction, reflected_direction)
    stacked = {k: np.stack(v, axis=1) for k, v in columns.items()}
    return GlassReference(reflected=mirror.radiance, **stacked)  # type: ignore[arg-type]


@partial(jax.jit, static_argnames=("method",))
def _channel(
    method: RefractMethod,
    glass: Environment,
    centre: jax.Array,
    glass_box: tuple[jax.Array, jax.Array],
    environment: Environment,
    probe: jax.Array,
    room: tuple[jax.Array, jax.Array],
    x: jax.Array,
    view: jax.Array,
    normal: jax.Array,
    eta: jax.Array,
    fresnel: Callable[[jax.Array], jax.Array] | None,
    channel: jax.Array,
) -> tuple[RefractLookup, jax.Array, jax.Array, jax.Array]:
    reflectance = channel_reflectance(fresnel, eta, channel)
    found = refract_lookup(
        method, glass, centre, glass_box, environment, probe, room, x, view, normal, eta,
        reflectance,
    )  # fmt: skip
    transmitted = fetch(environment, jnp.asarray(found.direction))[0]
    cos_in = jnp.clip(-jnp.sum(view * normal, axis=1), 0.0, 1.0)
    mirror = view + 2.0 * cos_in[:, None] * normal
    reflection = lookup(
        method.environment, environment, x - probe, mirror, (room[0] - probe, room[1] - probe)
    )
    reflected = fetch(environment, reflection.direction)[0]
    return found, transmitted, reflected, reflectance(cos_in)


def refract_measure(
    method: RefractMethod,
    glass_map: Environment,
    glass: geometry.GlassSphere | geometry.GlassBox,
    environment: Environment,
    probe: F64,
    room: tuple[F64, F64],
    samples: GlassSamples,
    etas: Sequence[float],
    reference: GlassReference,
    fresnel: Callable[[jax.Array], jax.Array] | None = None,
) -> RefractMeasurement:
    """``method``'s errors on ``samples`` (module docstring) with the glass's map
    ``glass_map`` and the room's map ``environment`` from ``probe``, its answers per
    channel and the pixels' colour it gives (kept by :mod:`shadefit.data.memo`).
    ``fresnel`` (cos θ → RGB reflectance at the air's side; a JAX pytree that the memo
    can fingerprint, e.g. :class:`fits.EmittedFresnel`) weighs reflection and
    transmission as the emitted shader does; None: Schlick with F0 from each channel's
    index."""
    probe = np.asarray(probe, np.float64)
    box = (np.asarray(room[0], np.float64), np.asarray(room[1], np.float64))
    etas = tuple(float(e) for e in etas)
    return memoised(
        "reflect.refract_measure",
        (method, glass_map, glass, environment, probe, box, samples, etas, reference, fresnel),
        lambda: _refract_measure(
            method, glass_map, glass, environment, probe, box, samples, etas, reference, fresnel
        ),
        code=REFLECT_CODE,
    )


def _refract_measure(
    method: RefractMethod,
    glass_map: Environment,
    glass: geometry.GlassSphere | geometry.GlassBox,
    environment: Environment,
    probe: F64,
    room: tuple[F64, F64],
    samples: GlassSamples,
    etas: Sequence[float],
    reference: GlassReference,
    fresnel: Callable[[jax.Array], jax.Array] | None,
) -> RefractMeasurement:
    centre = np.asarray(geometry.glass_centre(glass), np.float64)
    if isinstance(glass, geometry.GlassSphere):
        half = np.full(3, glass.radius)
        box = (-half, half)
    else:
        box = (np.asarray(glass.low) - centre, np.asarray(glass.high) - centre)
    colour = np.zeros((len(samples), 3))
    transmitted_part = np.zeros((len(samples), 3))
    exact_weights = np.zeros((len(samples), 3))  # the method's reads, the exact weights
    angles, answers, codes = [], [], []
    with float64():
        args = [jnp.asarray(a, jnp.float64) for a in (samples.x, samples.view, samples.normal)]
        for c, eta in enumerate(etas):
            found, transmitted, reflected, reflection = _channel(
                method,
                glass_map,
                jnp.asarray(centre),
                (jnp.asarray(box[0]), jnp.asarray(box[1])),
                environment,
                jnp.asarray(probe, jnp.float64),
                (jnp.asarray(room[0], jnp.float64), jnp.asarray(room[1], jnp.float64)),
                *args,
                jnp.asarray(eta, jnp.float64),
                fresnel,
                jnp.asarray(c),
            )
            found = RefractLookup(*(np.asarray(a) for a in found))
            through = np.asarray(transmitted)[:, c]
            mirror = np.asarray(reflected)[:, c]
            transmitted_part[:, c] = found.weight * through
            colour[:, c] = mirror * np.asarray(reflection) + transmitted_part[:, c]
            exact_weights[:, c] = (
                reference.reflectance[:, c] * mirror + reference.transmittance[:, c] * through
            )
            out = ~reference.trapped[:, c]
            direction = np.asarray(found.direction)
            angles.append(angles_between(direction[out], reference.hit[out, c] - probe))
            answers.append(found)
            codes.append(np.asarray(found.code))
    angle = np.concatenate(angles) if angles else np.zeros(0)
    exact_transmitted = reference.transmittance * reference.transmitted
    metrics = RefractMetrics(
        p99_angle=float(np.percentile(angle, 99)) if angle.size else 0.0,
        max_angle=float(angle.max()) if angle.size else 0.0,
        radiance_rmse=float(np.sqrt(np.mean((colour - reference.colour) ** 2))),
        transmitted_rmse=float(np.sqrt(np.mean((transmitted_part - exact_transmitted) ** 2))),
        weights_rmse=float(np.sqrt(np.mean((colour - exact_weights) ** 2))),
        lookup_rmse=float(np.sqrt(np.mean((exact_weights - reference.colour) ** 2))),
        internal=float(np.mean(np.any(reference.bounces > 0, axis=1))),
        trapped=float(np.mean(np.any(reference.trapped, axis=1))),
        fallbacks=float(np.mean(np.stack(codes) != 0)),
    )
    return RefractMeasurement(metrics, answers, colour)
