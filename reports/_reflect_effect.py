"""Thesis II in ``shadefit run`` (the ``reflect`` effect; its tables:
:mod:`._reflect_scene`): per reflector, every lookup method and knob measured against the
exact ray trace of its camera pixels' reflected rays, the cheapest within the budget
emitted (:func:`fits.reflect_part`) next to the Fresnel functions it multiplies by, run on
the GPU with a GPU-rendered cube map, gated and reported.

The choice is made on the cube map traced at the reference point's resolution (what
the GPU renders, in float64): cost is cube-map reads per pixel (:func:`reflect.fetches`,
deterministic, what the shader's time scales with). The GPU rows then measure the
emitted function itself: its lookups against the JAX mirror on the same GPU cube map,
and its errors against the reference, which the budget bounds.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import jax.numpy as jnp
import numpy as np
from numpy.typing import NDArray

from shadefit import geometry, reflect
from shadefit.data.memo import memoised
from shadefit.fits import (
    Candidate,
    Choice,
    EmittedReflector,
    Language,
    ShaderPart,
    TargetAgreement,
    check_sample_function,
    choose,
    glsl_identifier,
    reflect_part,
)
from shadefit.fresnel import ColourSettings, float64, load_metal, rgb_reflectance

from ._coverage import require_seen
from ._effect import (
    STUDIES_LEFT_OUT,
    CheckRow,
    ChoiceRow,
    Figure,
    RunContext,
    Section,
    table_section,
)
from ._frame import FramePart, Shading, default_shader, metal_f0
from ._images import pixels_png
from ._reflect_figures import iterations_png, pareto_angle_png, resolution_png, study_png
from ._reflect_scene import Reflector, ReflectSetup
from ._shader_targets import target_paragraph, target_results, target_rows
from ._two_bounce import Bouncer, two_bounce_map, two_bounce_samples, with_gpu_texels

__all__ = ["ReflectMeasured", "measure_reflect", "unmet"]

#: The subpackages whose code computes this effect's studies (memo keys).
_CODE = ("reports", "reflect", "geometry", "fresnel")

#: The knobs every study follows (and the chosen one).
STUDY_KNOBS = ("classical", "box", "fixed_point:2", "robust:8x2")
#: Cube-map resolutions of the resolution study (texels a face side).
STUDY_RESOLUTIONS = (32, 64, 128, 256)
#: The size study: spheres of these radii (metres) around the reference point.
STUDY_RADII = (0.2, 0.5, 1.0)
#: The distance study: a sphere of radius 0.3 m whose centre is this far (metres) from
#: the reference point, towards the room's centre.
STUDY_OFFSETS = (0.0, 0.25, 0.5, 1.0)
STUDY_RADIUS = 0.3
STUDY_SAMPLES = 4096
STUDY_SEED = 2005
#: The resolution where the cube map's p99 is this many times the exact-distance one is
#: where texel sampling, not the search, dominates.
TEXEL_DOMINANCE = 2.0
#: Samples of one reflector at most (a reflector filling a large camera is strided).
MAX_REFLECTOR_SAMPLES = 1 << 18
#: GPU lookups that differ from the JAX mirror on the same cube map by more than this
#: angle (degrees; float32 against float64, about 1e-5° measured) …
MIRROR_ANGLE = 1e-3
#: … may be at most this fraction (a texel boundary crossed under float32 rounding).
MIRROR_LIMIT = 1e-3


@dataclass
class ReflectorResult:
    """One reflector measured: its samples, every candidate and the studies."""

    spec: Reflector
    origin: NDArray[np.float64]
    cube_size: int
    samples: reflect.Samples
    fresnel: NDArray[np.float64]  # (N, 3) exact RGB reflectance at each sample
    measured: dict[str, reflect.MetricSet]
    found: dict[str, NDArray[np.float64]]  # knob → the map's point in its direction
    codes: dict[str, NDArray[np.int32]]
    radiance: dict[str, NDArray[np.float64]]  # knob → radiance read
    choice: Choice
    resolution: dict[str, list[tuple[int, float]]]
    exact: dict[str, float]  # knob → p99 angle with exact distances
    exact_metrics: dict[str, reflect.MetricSet]  # knob → every metric, exact distances
    #: The chosen knob's radiance RMSE on the map, split: ``texels`` (what the map shows
    #: in the looked-up directions against the exact environment there) and ``search``
    #: (the exact environment there against the true hits).
    radiance_parts: dict[str, float]
    texel_dominated_below: int | None
    sizes: dict[str, list[float]]
    offsets: dict[str, list[float]]
    #: The cube map traced at the point's resolution (the one the choice is made on).
    cube: reflect.CubeMap
    gpu: dict[str, Any] = field(default_factory=dict)
    #: Two bounces (:mod:`._two_bounce`): the second-pass map, where the others'
    #: texels are, the one-bounce choice and its errors against the two-bounce trace.
    second: dict[str, Any] = field(default_factory=dict)


def unmet(item: str, choice: Choice) -> str:
    """The failure line of an item (a reflector, a glass) whose thesis II budget
    (``p99_angle``, ``radiance_rmse``) no candidate met, with the best reached."""
    best = choice.best
    return (
        f"{item}: no method meets {choice.budget.describe()} (best {best.knob}: p99 "
        f"{best.metrics['p99_angle']:.3g}°, radiance RMSE {best.metrics['radiance_rmse']:.3g})"
    )


def _knob_key(knob: str) -> str:
    return knob.replace(":", "_")


def _stride(samples: reflect.Samples) -> reflect.Samples:
    if len(samples) <= MAX_REFLECTOR_SAMPLES:
        return samples
    return samples.subset(slice(None, None, -(-len(samples) // MAX_REFLECTOR_SAMPLES)))


def _visible(
    environment: geometry.CompiledScene, origin: NDArray[np.float64], samples: reflect.Samples
) -> reflect.Samples:
    """The samples whose shaded point the reference point sees (a study's sphere may
    reach into a box or through the floor); kept by :mod:`shadefit.data.memo`."""

    def compute() -> reflect.Samples:
        towards = samples.x - origin
        distance = np.linalg.norm(towards, axis=1)
        hit = geometry.trace(environment, origin, towards / distance[:, None])
        return samples.subset(hit.t > distance)

    return memoised("reports.reflect_visible", (environment, origin, samples), compute, code=_CODE)


def _measure_reflector(
    spec: Reflector,
    scene: geometry.SceneGeometry,
    compiled: geometry.CompiledScene,
    camera: tuple[geometry.Images, NDArray[np.float64]],
    knobs: Sequence[str],
    settings: ColourSettings,
    progress: Any,
    studies: bool = True,
) -> ReflectorResult:
    environment = compiled.without_reflectors()
    reference = scene.point(spec.point)
    origin = np.asarray(reference.position, np.float64)
    room = (np.asarray(scene.room_min, np.float64), np.asarray(scene.room_max, np.float64))
    image, eye = camera
    samples = reflect.camera_samples(
        environment, origin, image, eye, compiled.shape_names.index(spec.shape)
    )
    require_seen(spec.node, f"reflector {spec.shape!r}", len(samples))
    samples = _stride(samples)
    progress(f"reflect: {spec.shape}: {len(samples)} reflected rays, {len(knobs)} candidates")

    def cube(size: int) -> reflect.CubeMap:
        views = geometry.ViewSet(
            f"cube:{spec.point}", tuple(geometry.cube_views(reference.position, size)), environment
        )
        return reflect.cube_map(geometry.traced_set(views))

    with float64():
        exact = reflect.ExactEnvironment(geometry.scene_arrays(environment), jnp.asarray(origin))
    chosen_map = cube(reference.cube_size)
    measured, found, codes, radiance, candidates = _measure_candidates(
        samples, chosen_map, origin, room, knobs
    )
    choice = choose(candidates, spec.budget)
    emitted = choice.emitted.knob
    followed = list(dict.fromkeys([k for k in STUDY_KNOBS if k in knobs] + [emitted]))
    progress(
        f"reflect: {spec.shape}: resolution and exact-distance studies"
        if studies
        else f"reflect: {spec.shape}: exact distances"
    )
    exact_metrics = {
        k: reflect.measure(reflect.Method.parse(k), exact, samples, origin, room) for k in followed
    }
    exact_p99 = {k: m.p99_angle for k, m in exact_metrics.items()}
    looked = found[emitted] - origin  # o itself where the map stores nothing there
    looked = np.where(np.linalg.norm(looked, axis=1, keepdims=True) > 0, looked, samples.r)
    _, truth_there, _ = reflect.read(exact, origin, looked)
    radiance_parts = {
        "map": measured[emitted].radiance_rmse,
        "texels": float(np.sqrt(np.mean((radiance[emitted] - truth_there) ** 2))),
        "search": float(np.sqrt(np.mean((truth_there - samples.hit_radiance) ** 2))),
    }
    resolution: dict[str, list[tuple[int, float]]] = {k: [] for k in followed if studies}
    dominated: int | None = None
    for size in STUDY_RESOLUTIONS if studies else ():
        environment_map = chosen_map if size == reference.cube_size else cube(size)
        for k in followed:
            p99 = (
                measured[k].p99_angle
                if size == reference.cube_size
                else reflect.measure(
                    reflect.Method.parse(k), environment_map, samples, origin, room
                ).p99_angle
            )
            resolution[k].append((size, p99))
            if k == emitted and p99 > TEXEL_DOMINANCE * max(exact_p99[k], 1e-12):
                dominated = size
    sizes: dict[str, list[float]] = {}
    offsets: dict[str, list[float]] = {}
    if studies:
        sizes = _study(environment, origin, room, chosen_map, exact, followed, STUDY_RADII, None)
        toward = (room[0] + room[1]) / 2 - origin
        norm = float(np.linalg.norm(toward))
        axis = toward / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
        offsets = _study(
            environment, origin, room, chosen_map, exact, followed, STUDY_OFFSETS, axis
        )
    with float64():
        fresnel = rgb_reflectance(load_metal(spec.metal).constants, samples.cos_theta, settings)
    return ReflectorResult(
        spec,
        origin,
        reference.cube_size,
        samples,
        np.asarray(fresnel),
        measured,
        found,
        codes,
        radiance,
        choice,
        resolution,
        exact_p99,
        exact_metrics,
        radiance_parts,
        dominated,
        sizes,
        offsets,
        cube=chosen_map,
    )


def _measure_candidates(
    samples: reflect.Samples,
    cube: reflect.CubeMap,
    origin: NDArray[np.float64],
    room: tuple[NDArray[np.float64], NDArray[np.float64]],
    knobs: Sequence[str],
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], dict[str, Any], list[Candidate]]:
    """Every knob's lookup of ``samples`` on ``cube``: metrics, found points, codes,
    radiances read, and the candidates the choice ranks."""
    measured, found, codes, radiance, candidates = {}, {}, {}, {}, []
    for knob in knobs:
        method = reflect.Method.parse(knob)
        lookup = reflect.evaluate(method, cube, samples, origin, room)
        metrics = reflect.metrics(
            lookup.direction, lookup.code, lookup.radiance, lookup.shape, samples, origin
        )
        measured[knob], codes[knob], radiance[knob] = metrics, lookup.code, lookup.radiance
        found[knob] = lookup.point
        candidates.append(
            Candidate(
                knob, metrics.budgeted(), float(reflect.fetches(method)), (), metrics.as_dict()
            )
        )
    return measured, found, codes, radiance, candidates


def _second_bounce(
    results: list[ReflectorResult],
    setup: ReflectSetup,
    compiled: geometry.CompiledScene,
    context: RunContext,
) -> None:
    """Every ``bounces = 2`` reflector measured again on its second-pass map against the
    exact two-bounce trace (:mod:`._two_bounce`); its one-bounce choice kept for the
    report. The others are shaded by the methods chosen for them on one bounce."""
    shapes = compiled.shape_names
    chosen = {r.spec.shape: r.choice.emitted.knob for r in results}
    first = {r.spec.shape: r.cube for r in results}  # the one-bounce maps, before any change
    for r in results:
        if r.spec.bounces != 2:
            continue
        shape = shapes.index(r.spec.shape)
        others = [
            Bouncer(
                shapes.index(o.spec.shape),
                first[o.spec.shape],
                o.origin,
                reflect.Method.parse(chosen[o.spec.shape]),
                o.spec.metal,
            )
            for o in results
            if o is not r
        ]
        room = setup.room
        context.progress(f"reflect: {r.spec.shape}: the second bounce ({len(others)} reflectors)")
        samples, met = two_bounce_samples(
            r.samples, compiled, shape, others, r.origin, room, context.settings
        )
        point = setup.scene.point(r.spec.point)
        views = geometry.ViewSet(
            f"cube:{r.spec.point}",
            tuple(geometry.cube_views(point.position, point.cube_size)),
            compiled.without_reflectors(),
        )
        cube, position, normal, towards, texels = two_bounce_map(
            views, compiled, shape, others, room, context.settings
        )
        one = r.choice.emitted.knob
        on_one = reflect.evaluate(reflect.Method.parse(one), r.cube, samples, r.origin, room)
        without = reflect.metrics(
            on_one.direction, on_one.code, on_one.radiance, on_one.shape, samples, r.origin
        )
        measured, found, codes, radiance, candidates = _measure_candidates(
            samples, cube, r.origin, room, setup.knobs
        )
        r.second = {
            "one_bounce_choice": one,
            "one_bounce_metrics": r.measured[one].as_dict(),
            "one_bounce_map_on_two_bounces": without.as_dict(),
            "sees_another_reflector": float(np.mean(met)),
            "texels_on_another_reflector": float(np.mean(texels)),
            "shaded_by": {o.spec.shape: chosen[o.spec.shape] for o in results if o is not r},
            "bouncers": others,  # the frame's exact trace sees the same
            "texels": (position, normal, towards, texels),
        }
        r.samples, r.cube = samples, cube
        r.measured, r.found, r.codes, r.radiance = measured, found, codes, radiance
        r.choice = choose(candidates, r.spec.budget)


def _exact_cell(r: ReflectorResult, knob: str) -> str:
    """The report's exact-distance column: p99 and radiance RMSE when the knob is
    followed by the studies (the others were not measured so)."""
    m = r.exact_metrics.get(knob)
    return "" if m is None else f"{m.p99_angle:.3g} / {m.radiance_rmse:.3g}"


def _texel_part(r: ReflectorResult) -> str:
    parts = r.radiance_parts
    return (
        f"Its radiance RMSE {parts['map']:.3g} splits into the map's texels, "
        f"{parts['texels']:.3g} (what the {r.cube_size}² map shows in the directions it "
        "looked up against the exact environment in those directions: nearest-texel "
        f"sampling, which a finer map reduces and more iterations do not), and the search, "
        f"{parts['search']:.3g} (the exact environment in those directions against the true "
        "hits: which a better method reduces). "
    )


def _flattered(r: ReflectorResult) -> str:
    """Where the map's p99 is below the exact-distance one: the texels flatter a knob."""
    flattered = [
        f"{k} ({r.measured[k].p99_angle:.3g}° on the map, {m.p99_angle:.3g}° exact)"
        for k, m in r.exact_metrics.items()
        if k in r.measured and r.measured[k].p99_angle < m.p99_angle
    ]
    if not flattered:
        return ""
    return (
        "The map flatters " + ", ".join(flattered) + ": its texels happen to land nearer the "
        "true hits than the search finds with exact distances, so a finer map may read worse. "
    )


def _study(
    environment: geometry.CompiledScene,
    origin: NDArray[np.float64],
    room: tuple[NDArray[np.float64], NDArray[np.float64]],
    cube: reflect.CubeMap,
    exact: reflect.ExactEnvironment,
    knobs: Sequence[str],
    values: Sequence[float],
    axis: NDArray[np.float64] | None,
) -> dict[str, list[float]]:
    """p99 angles of ``knobs`` (cube map and exact distances) over spheres: of radius
    ``value`` around ``origin`` (``axis`` None), or of :data:`STUDY_RADIUS` offset by
    ``value`` along ``axis``."""
    out: dict[str, list[float]] = {}
    for value in values:
        centre = origin if axis is None else origin + value * axis
        radius = value if axis is None else STUDY_RADIUS
        drawn = reflect.sphere_samples(
            environment, origin, centre, radius, STUDY_SAMPLES, STUDY_SEED, room
        )
        samples = _visible(environment, origin, drawn)
        for k in knobs:
            method = reflect.Method.parse(k)
            for label, env in ((k, cube), (f"{k} exact", exact)):
                p99 = (
                    reflect.measure(method, env, samples, origin, room).p99_angle
                    if len(samples)
                    else float("nan")
                )
                out.setdefault(label, []).append(p99)
    return out


@dataclass
class ReflectMeasured:
    setup: ReflectSetup
    compiled: geometry.CompiledScene
    camera: geometry.Images
    reflectors: list[ReflectorResult]
    effect: str = "reflect"
    figures: list[Figure] = field(default_factory=list)
    files: list[tuple[str, bytes]] = field(default_factory=list)
    agreements: list[TargetAgreement] = field(default_factory=list)  # further targets

    @property
    def failures(self) -> list[str]:
        return [unmet(r.spec.shape, r.choice) for r in self.reflectors if r.choice.chosen is None]

    def emitted(self, r: ReflectorResult) -> reflect.Method:
        return reflect.Method.parse(r.choice.emitted.knob)

    def _items(self) -> list[EmittedReflector]:
        scene = self.setup.scene
        items = []
        for r in self.reflectors:
            m = r.measured[r.choice.emitted.knob]
            items.append(
                EmittedReflector(
                    r.spec.shape,
                    r.spec.point,
                    tuple(float(v) for v in r.origin),  # type: ignore[arg-type]
                    scene.room_min,
                    scene.room_max,
                    self.emitted(r),
                    r.spec.fresnel,
                    r.cube_size,
                    f"p99 {m.p99_angle:.3g} deg, radiance RMSE {m.radiance_rmse:.3g} "
                    f"(traced cube map, {len(r.samples)} camera rays)",
                )
            )
        return items

    def shader(self, context: RunContext) -> ShaderPart:
        return reflect_part(self._items(), context.glsl)

    def frame_parts(self, glsl: str, context: RunContext) -> list[FramePart]:
        """Every reflector's pixels in the frame (:mod:`._frame`): the exact reflection
        (every camera pixel's reflected ray traced, times the exact Fresnel there), the
        emitted ``reflect_<shape>`` with the GPU's cube map, and the engine default
        (classical lookup of that map × Schlick with the metal's F0)."""
        environment = self.compiled.without_reflectors()
        schlick: dict[str, NDArray[np.float64]] = {}
        defaults = []
        for r, item in zip(self.reflectors, self._items(), strict=True):
            name = f"sf_default_fresnel_{item.identifier}"
            schlick[name] = metal_f0(r.spec.metal, context.settings)
            defaults.append(replace(item, method=reflect.Method("classical"), fresnel=name))
        default_glsl = default_shader([reflect_part(defaults, context.glsl)], schlick, context)
        parts = []
        for r in self.reflectors:
            spec = r.spec
            shape = self.compiled.shape_names.index(spec.shape)
            s = reflect.camera_samples(environment, r.origin, self.camera, self.setup.eye, shape)
            if r.second:  # the exact two-bounce trace of every pixel
                s, _ = two_bounce_samples(
                    s,
                    self.compiled,
                    shape,
                    r.second["bouncers"],
                    r.origin,
                    self.setup.room,
                    context.settings,
                )
            with float64():
                fresnel = np.asarray(
                    rgb_reflectance(load_metal(spec.metal).constants, s.cos_theta, context.settings)
                )
            name = f"reflect_{glsl_identifier(spec.shape)}"
            cubes = {"sf_environment": np.asarray(r.gpu["cube"].rgba, np.float32)}
            view = s.x - self.setup.eye
            view /= np.linalg.norm(view, axis=1, keepdims=True)
            looked_up = Shading(
                glsl, f"vec4({name}_radiance(sf_environment, a, b), 1.0)", cubes=cubes
            )
            emitted_fresnel = Shading(
                glsl, f"vec4(a * {spec.fresnel}(clamp(-dot(c, b), 0.0, 1.0)), 1.0)"
            )
            call = f"vec4({name}(sf_environment, a, b, c), 1.0)"
            parts.append(
                FramePart(
                    self.effect,
                    spec.shape,
                    s.pixel,
                    s.hit_radiance * fresnel,
                    Shading(glsl, call, cubes=cubes),
                    Shading(
                        default_glsl,
                        call,
                        cubes={
                            "sf_environment": np.asarray(r.gpu["cube_one_bounce"].rgba, np.float32)
                        },
                    ),
                    {
                        "lookup": looked_up.run([s.x, s.r], f"{name}_frame_lookup") * fresnel,
                        "fresnel": emitted_fresnel.run(
                            [s.hit_radiance, s.normal, view], f"{name}_frame_fresnel"
                        ),
                    },
                    {
                        "reference": "every pixel's reflected ray traced in float64 through the "
                        "environment (the scene without its reflectors), its hit's radiance "
                        "times the exact spectral Fresnel at the pixel's incidence",
                        "default_f0": [
                            float(v)
                            for v in schlick[f"sf_default_fresnel_{glsl_identifier(spec.shape)}"]
                        ],
                    },
                )
            )
        return parts

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        context.progress("reflect: running the emitted reflections on the GPU")
        rows: list[CheckRow] = []
        gpu_maps = {}
        for r in self.reflectors:
            views = geometry.view_set(self.setup.scene, self.compiled, f"cube:{r.spec.point}")
            gpu_maps[r.spec.shape] = reflect.cube_map(geometry.gpu_set(views))
        for r in self.reflectors:
            spec, s = r.spec, r.samples
            gpu_map = gpu_maps[spec.shape]
            if r.second:  # the second pass: the others' texels shaded by their functions
                gpu_map = self._second_pass(glsl, r, gpu_maps)
            name = f"reflect_{glsl_identifier(spec.shape)}"
            lookup = reflect.run_reflection(
                glsl, f"{name}_lookup(sf_environment, a, b)", gpu_map, [s.x, s.r], f"{name}_lookup"
            )
            radiance = reflect.run_reflection(
                glsl,
                f"vec4({name}_radiance(sf_environment, a, b), 1.0)",
                gpu_map,
                [s.x, s.r],
                f"{name}_radiance",
            )
            view = s.x - self.setup.eye
            view /= np.linalg.norm(view, axis=1, keepdims=True)
            colour = reflect.run_reflection(
                glsl,
                f"vec4({name}(sf_environment, a, b, c), 1.0)",
                gpu_map,
                [s.x, s.normal, view],
                name,
            )
            direction = lookup[:, :3].astype(np.float64)
            code = np.rint(lookup[:, 3]).astype(np.int32)
            finite = bool(np.all(np.isfinite(lookup)) and np.all(np.isfinite(colour)))
            safe = np.where(np.linalg.norm(direction, axis=1, keepdims=True) > 0, direction, s.r)
            mirror = reflect.evaluate(self.emitted(r), gpu_map, s, r.origin, self.setup.room)
            disagree = float(np.mean(reflect.angles_between(safe, mirror.direction) > MIRROR_ANGLE))
            gpu_rad = radiance[:, :3].astype(np.float64)
            point, _, shape = reflect.read(gpu_map, r.origin, safe)  # as the candidates' reads
            metrics = reflect.metrics(safe, code, gpu_rad, shape, s, r.origin)
            truth = s.hit_radiance * r.fresnel
            colour_rmse = float(np.sqrt(np.mean((colour[:, :3] - truth) ** 2)))
            r.gpu = {
                "function": name,
                "cube": gpu_map,
                "cube_one_bounce": gpu_maps[spec.shape],
                "metrics": metrics.as_dict(),
                "mirror_disagreement": disagree,
                "colour_rmse": colour_rmse,
                "colour": colour[:, :3].astype(np.float64),
                "found": point,
                "code": code,
                "radiance": gpu_rad,
                "shape": shape,
            }
            knob = r.choice.emitted.knob
            for check, measured, limit in (
                ("finite", 0.0 if finite else np.inf, 0.0),
                ("mirror", disagree, MIRROR_LIMIT),
                ("p99_angle", metrics.p99_angle, spec.budget["p99_angle"]),
                ("radiance_rmse", metrics.radiance_rmse, spec.budget["radiance_rmse"]),
            ):
                rows.append(CheckRow(self.effect, spec.shape, knob, name, check, measured, limit))
            if self.setup.targets:
                context.progress(f"reflect: {name} in {', '.join(self.setup.targets)}")
                mine = self._check_targets(
                    spec.shape,
                    name,
                    knob,
                    gpu_map,
                    [s.x, s.r],
                    [s.x, s.normal, view],
                    {"lookup": lookup, "radiance": radiance, "colour": colour},
                    context,
                )
                self.agreements += mine
                rows += target_rows(self.effect, mine)
        return rows

    def _second_pass(
        self, glsl: str, r: ReflectorResult, gpu_maps: dict[str, reflect.CubeMap]
    ) -> reflect.CubeMap:
        """The GPU's second-pass map of a two-bounce reflector: its one-bounce map with
        the texels that show another reflector (where the traced second-pass map has
        them) shaded by that reflector's emitted ``reflect_<shape>`` on the GPU, with its
        own GPU map."""
        position, normal, towards, texels = r.second["texels"]
        shapes = np.asarray(r.cube.shape).reshape(-1)[texels]
        radiance = np.zeros((len(position), 3))
        for o in self.reflectors:
            on = shapes == self.compiled.shape_names.index(o.spec.shape)
            if o is r or not on.any():
                continue
            other = f"reflect_{glsl_identifier(o.spec.shape)}"
            radiance[on] = reflect.run_reflection(
                glsl,
                f"vec4({other}(sf_environment, a, b, c), 1.0)",
                gpu_maps[o.spec.shape],
                [position[on], normal[on], towards[on]],
                f"{other}_second_pass",
            )[:, :3]
        return with_gpu_texels(gpu_maps[r.spec.shape], r.cube, texels, radiance)

    def _check_targets(
        self,
        shape: str,
        name: str,
        knob: str,
        cube: reflect.CubeMap,
        ray: list[NDArray[np.float64]],
        shading: list[NDArray[np.float64]],
        glsl: dict[str, NDArray[np.float32]],
        context: RunContext,
    ) -> list[TargetAgreement]:
        """The reflector's three functions in every further target, on the same cube map
        and samples as the GLSL's (the lookup judged by its direction and code)."""

        def env(language: Language) -> str:
            return language.texture_argument("sf_environment", cube=True)

        def vec4(language: Language, call: str) -> str:
            return f"{language.type_name('vec4')}({call}, 1.0)"

        calls = {
            "lookup": (f"{name}_lookup", lambda L: f"{name}_lookup({env(L)}, a, b)", ray),
            "radiance": (
                f"{name}_radiance",
                lambda L: vec4(L, f"{name}_radiance({env(L)}, a, b)"),
                ray,
            ),
            "colour": (name, lambda L: vec4(L, f"{name}({env(L)}, a, b, c)"), shading),
        }
        cubes = {"sf_environment": np.asarray(cube.rgba, np.float32)}
        out = []
        for key, (function, call, inputs) in calls.items():
            out += check_sample_function(
                context.target_files,
                self.setup.targets,
                function,
                call,
                inputs,
                glsl[key],
                item=shape,
                candidate=knob,
                cubes=cubes,
                direction=key == "lookup",
            )
        return out

    # -- outputs -----------------------------------------------------------------------
    def _npz(self, r: ReflectorResult) -> bytes:
        s = r.samples
        arrays: dict[str, NDArray[Any]] = {
            "origin": r.origin,
            "x": s.x,
            "r": s.r,
            "normal": s.normal,
            "cos_theta": s.cos_theta,
            "pixel": s.pixel,
            "hit": s.hit,
            "hit_shape": s.hit_shape,
            "hit_radiance": s.hit_radiance,
            "hidden": s.hidden,
            "fresnel": r.fresnel,
        }
        for knob in r.measured:
            arrays[f"found_{_knob_key(knob)}"] = r.found[knob]
            arrays[f"code_{_knob_key(knob)}"] = r.codes[knob]
            arrays[f"radiance_{_knob_key(knob)}"] = r.radiance[knob]
        if r.gpu:
            arrays["found_gpu"] = r.gpu["found"]
            arrays["code_gpu"] = r.gpu["code"]
            arrays["colour_gpu"] = r.gpu["colour"]
            arrays["radiance_gpu"] = r.gpu["radiance"]  # what the GPU's lookup read
            arrays["shape_gpu"] = r.gpu["shape"]  # the shape id of the texel it read
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return buffer.getvalue()

    def _images(self, r: ReflectorResult) -> bytes:
        s = r.samples
        truth = s.hit_radiance * r.fresnel
        chosen = r.gpu["colour"] if r.gpu else r.radiance[r.choice.emitted.knob] * r.fresnel
        colours = [
            truth,
            *(r.radiance[k] * r.fresnel for k in ("classical", "box") if k in r.radiance),
            chosen,
        ]
        return pixels_png(
            self.camera.radiance,
            s.pixel,
            colours,
            np.max(np.abs(chosen - truth), axis=1),
            max(r.spec.budget["radiance_rmse"], 1e-6),
        )

    def _figures(self, context: RunContext) -> list[Figure]:
        figures: list[Figure] = []
        pending: list[tuple[str, Callable[[], bytes], str, str]] = []
        for r in self.reflectors:
            shape = r.spec.shape
            key = _knob_key(shape)
            emitted = r.choice.emitted.knob
            budget = r.spec.budget["p99_angle"]
            rows = [
                {
                    "knob": k,
                    "method": k.partition(":")[0],
                    "fetches": reflect.fetches(reflect.Method.parse(k)),
                    "p99_angle": m.p99_angle,
                }
                for k, m in r.measured.items()
            ]
            points = [
                (k, float(reflect.fetches(reflect.Method.parse(k))), m.p99_angle)
                for k, m in r.measured.items()
            ]
            room_side = max(
                b - a
                for a, b in zip(self.setup.scene.room_min, self.setup.scene.room_max, strict=True)
            )
            pending += [
                (
                    f"reflect_{key}_images.png",
                    partial(self._images, r),
                    f"{shape}: the traced reflection (reference × exact Fresnel), classical "
                    f"environment mapping, the box proxy, and the chosen {emitted} as the GPU "
                    "ran it (× the emitted Fresnel), then the largest channel of its error "
                    f"(white: {r.spec.budget['radiance_rmse']:g} or more).",
                    f"Reflections on {shape}: reference, classical, box proxy, chosen, error",
                ),
                (
                    f"reflect_{key}_iterations.png",
                    context.plot(iterations_png, f"{shape}: error against reads", rows, budget),
                    f"{shape}: p99 lookup angle of every method against its cube-map reads per "
                    "pixel (labels: iterations, or steps x iterations); dashed: the budget.",
                    f"p99 angle against reads for {shape}",
                ),
                (
                    f"reflect_{key}_pareto.png",
                    context.plot(pareto_angle_png, shape, points, emitted, budget),
                    f"{shape}: every candidate's cost (reads) and p99 angle; the choice ringed.",
                    f"Cost against error for {shape}",
                ),
            ]
            if r.resolution:  # the studies (left out by --no-studies)
                pending += [
                    (
                        f"reflect_{key}_resolution.png",
                        context.plot(
                            resolution_png,
                            f"{shape}: error against resolution",
                            r.resolution,
                            r.exact,
                        ),
                        f"{shape}: p99 lookup angle against the cube map's face "
                        "resolution; dashed: the same knob with exact distances (no texels).",
                        f"p99 angle against resolution for {shape}",
                    ),
                    (
                        f"reflect_{key}_size.png",
                        context.plot(
                            study_png,
                            f"spheres around point {r.spec.point} (room's longest side "
                            f"{room_side:g} m)",
                            "sphere radius (m)",
                            list(STUDY_RADII),
                            r.sizes,
                        ),
                        "Reflector size: p99 angle for spheres of radius "
                        f"{', '.join(map(str, STUDY_RADII))} m around point {r.spec.point}, "
                        "random outward reflections; solid: the "
                        f"{r.cube_size}² cube map, dashed: exact distances.",
                        f"p99 angle against reflector size at {r.spec.point}",
                    ),
                    (
                        f"reflect_{key}_offset.png",
                        context.plot(
                            study_png,
                            f"a {STUDY_RADIUS} m sphere moved away from point {r.spec.point}",
                            "distance of its centre from the reference point (m)",
                            list(STUDY_OFFSETS),
                            r.offsets,
                        ),
                        f"Distance from the reference point: p99 angle for a {STUDY_RADIUS} m "
                        "sphere whose centre moves towards the room's centre.",
                        f"p99 angle against offset from {r.spec.point}",
                    ),
                ]
        for name, wait, caption, alt in pending:
            figures.append(Figure(name, wait(), caption, alt))
        return figures

    def summary_rows(self) -> list[str]:
        lines = [
            "",
            "| reflector | point | budget p99° / RMSE | chosen | reads | p99° (GPU) "
            "| radiance RMSE (GPU) | wrong surface |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in self.reflectors:
            knob = r.choice.emitted.knob
            gpu = r.gpu.get("metrics", {})
            lines.append(
                f"| {r.spec.shape} | {r.spec.point} | {r.spec.budget['p99_angle']:g} / "
                f"{r.spec.budget['radiance_rmse']:g} | {knob}"
                f"{'' if r.choice.chosen else ' (none meets)'} "
                f"| {reflect.fetches(reflect.Method.parse(knob))} "
                f"| {gpu.get('p99_angle', float('nan')):.3g} "
                f"| {gpu.get('radiance_rmse', float('nan')):.3g} "
                f"| {gpu.get('wrong_surface', float('nan')):.2%} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        out = []
        for r in self.reflectors:
            knob, gpu = r.choice.emitted.knob, r.gpu.get("metrics", {})
            out.append(
                ChoiceRow(
                    self.effect,
                    r.spec.shape,
                    f"p99 {r.spec.budget['p99_angle']:g}°, "
                    f"radiance RMSE {r.spec.budget['radiance_rmse']:g}",
                    knob,
                    r.choice.chosen is not None,
                    f"{reflect.fetches(reflect.Method.parse(knob))} cube-map reads",
                    f"p99 {gpu.get('p99_angle', float('nan')):.3g}°, radiance RMSE "
                    f"{gpu.get('radiance_rmse', float('nan')):.3g} (GPU)",
                )
            )
        return out

    def results_dict(self) -> dict[str, Any]:
        out = {}
        for r in self.reflectors:
            out[r.spec.shape] = {
                "point": r.spec.point,
                "material": r.spec.material,
                "cube_size": r.cube_size,
                "samples": len(r.samples),
                "budget": r.spec.budget.as_dict(),
                "chosen": r.choice.chosen.knob if r.choice.chosen else None,
                "emitted": r.choice.emitted.knob,
                "candidates": {
                    k: {"reads": reflect.fetches(reflect.Method.parse(k)), **m.as_dict()}
                    for k, m in r.measured.items()
                },
                "exact_distances_p99_angle": r.exact,
                "exact_distances": {k: m.as_dict() for k, m in r.exact_metrics.items()},
                "radiance_rmse_parts": r.radiance_parts,
                "resolution_p99_angle": {k: dict(v) for k, v in r.resolution.items()},
                "texel_dominated_at_or_below": r.texel_dominated_below,
                # None where --no-studies left them out
                "size_study": {"radii_m": list(STUDY_RADII), "p99_angle": r.sizes}
                if r.sizes
                else None,
                "offset_study": {"offsets_m": list(STUDY_OFFSETS), "p99_angle": r.offsets}
                if r.offsets
                else None,
                "gpu": {
                    k: v
                    for k, v in r.gpu.items()
                    if k in ("function", "metrics", "mirror_disagreement", "colour_rmse")
                },
                "samples_file": f"reflect_{_knob_key(r.spec.shape)}.npz",
                "bounces": r.spec.bounces,
                "second_bounce": {
                    k: v for k, v in r.second.items() if k not in ("bouncers", "texels")
                }
                or None,
            }
        return out

    def results(self) -> dict[str, Any]:
        return {
            "fallbacks": reflect.FALLBACKS,
            "reflectors": self.results_dict(),
            "targets": target_results(self.agreements, self.setup.targets),
        }

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        self.figures = self._figures(context)
        self.files = [
            (f"reflect_{_knob_key(r.spec.shape)}.npz", self._npz(r)) for r in self.reflectors
        ]
        head = [
            "reflector",
            "knob",
            "reads",
            "median °",
            "p99 °",
            "max °",
            "wrong surface (of hits seen)",
            "radiance RMSE",
            "p99 ° / radiance RMSE, exact distances",
            "fallbacks",
            "",
        ]
        table = []
        for r in self.reflectors:
            for k, m in r.measured.items():
                fallbacks = ", ".join(
                    f"{n} {c}" for n, c in m.fallbacks.items() if n != "found" and c
                )
                mark = (
                    "chosen"
                    if k == r.choice.emitted.knob
                    else (
                        "meets"
                        if r.choice.meets(next(c for c in r.choice.candidates if c.knob == k))
                        else ""
                    )
                )
                table.append(
                    [
                        r.spec.shape,
                        k,
                        reflect.fetches(reflect.Method.parse(k)),
                        f"{m.median_angle:.3g}",
                        f"{m.p99_angle:.3g}",
                        f"{m.max_angle:.3g}",
                        f"{m.wrong_surface:.2%} ({m.wrong_visible:.2%})",
                        f"{m.radiance_rmse:.3g}",
                        _exact_cell(r, k),
                        fallbacks or "none",
                        mark,
                    ]
                )
            if r.gpu:
                g = r.gpu["metrics"]
                fallbacks = ", ".join(
                    f"{n} {c}" for n, c in g["fallbacks"].items() if n != "found" and c
                )
                table.append(
                    [
                        r.spec.shape,
                        f"{r.choice.emitted.knob} on the GPU",
                        reflect.fetches(self.emitted(r)),
                        f"{g['median_angle']:.3g}",
                        f"{g['p99_angle']:.3g}",
                        f"{g['max_angle']:.3g}",
                        f"{g['wrong_surface']:.2%} ({g['wrong_surface_visible']:.2%})",
                        f"{g['radiance_rmse']:.3g}",
                        "",
                        fallbacks or "none",
                        f"mirror {r.gpu['mirror_disagreement']:.2%}",
                    ]
                )
        paragraphs = [
            "Each reflector's camera pixels are traced exactly; their reflected rays are traced "
            "through the environment (the scene without its reflectors, which is what the cube "
            "map stores) for the reference hit. Every method looks up the cube map traced from "
            "the reflector's reference point at that point's resolution (nearest texel, as the "
            "GPU reads it). Angles are between the looked-up direction and the true hit, seen "
            "from the reference point; wrong surface: the map shows another shape there; "
            "radiance: what the map shows against the hit's radiance. Cost: cube-map reads per "
            "pixel. The chosen knob is the cheapest that meets the budget; the GPU row is the "
            "emitted function run on a GPU-rendered cube map.",
        ]
        if not any(r.resolution for r in self.reflectors):
            paragraphs.append(f"Left out (--no-studies): {STUDIES_LEFT_OUT['reflect']}.")
        for r in self.reflectors:
            hidden = r.measured[r.choice.emitted.knob].hidden
            dominated = (
                f"texel sampling dominates the chosen knob's error at {r.texel_dominated_below}² "
                f"and below (its p99 more than {TEXEL_DOMINANCE:g}× the exact-distance "
                f"{r.exact[r.choice.emitted.knob]:.3g}°)"
                if r.texel_dominated_below
                else "the search, not texel sampling, dominates at every resolution studied"
                if r.resolution
                else "the resolution study was left out (--no-studies)"
            )
            gpu = (
                f" On the GPU: p99 {r.gpu['metrics']['p99_angle']:.3g}°, radiance RMSE "
                f"{r.gpu['metrics']['radiance_rmse']:.3g}, reflected colour (× the emitted "
                f"Fresnel) RMSE {r.gpu['colour_rmse']:.3g} against the traced hit × exact "
                f"Fresnel; {r.gpu['mirror_disagreement']:.2%} of lookups differ from the JAX "
                f"mirror by more than {MIRROR_ANGLE:g}°."
                if r.gpu
                else ""
            )
            if r.second:
                two = r.second
                m1, m0 = two["one_bounce_map_on_two_bounces"], two["one_bounce_metrics"]
                m2 = r.measured[r.choice.emitted.knob]
                paragraphs.append(
                    f"{r.spec.shape}, two bounces: {two['sees_another_reflector']:.1%} of its "
                    f"pixels see another reflector first ({two['texels_on_another_reflector']:.1%}"
                    " of its map's texels), shaded in its second-pass map by "
                    + ", ".join(f"{k}'s {v}" for k, v in two["shaded_by"].items())
                    + f". Its one-bounce choice {two['one_bounce_choice']} scored p99 "
                    f"{m0['p99_angle']:.3g}°, radiance RMSE {m0['radiance_rmse']:.3g} against "
                    f"the one-bounce trace; on the one-bounce map against the two-bounce trace "
                    f"(no second pass) {m1['p99_angle']:.3g}°, {m1['radiance_rmse']:.3g}; "
                    f"chosen on the second-pass map, {r.choice.emitted.knob}: "
                    f"{m2.p99_angle:.3g}°, {m2.radiance_rmse:.3g}. The studies below are of "
                    "the one-bounce map."
                )
            paragraphs.append(
                f"{r.spec.shape} (point {r.spec.point}, {r.cube_size}² faces, {len(r.samples)} "
                f"rays, {hidden:.2%} of them hit what the reference point cannot see): chosen "
                f"{r.choice.emitted.knob}; {dominated}. {_texel_part(r)}{_flattered(r)}{gpu}"
            )
        results = self.results()
        if self.setup.targets:
            paragraphs.append(
                target_paragraph(results["targets"], "lookup, radiance and colour functions")
            )
        return table_section(
            "Reflections: distance impostors against the exact ray trace (thesis II)",
            paragraphs,
            head,
            table,
            self.figures,
            results,
            self.files,
            folds=[
                (r.spec.shape, f"reflect_{glsl_identifier(r.spec.shape)}_") for r in self.reflectors
            ],
        )


def measure_reflect(setup: ReflectSetup, context: RunContext) -> ReflectMeasured:
    """Trace the camera, then measure every reflector's candidates and studies."""
    context.progress(f"reflect: tracing the camera for {len(setup.reflectors)} reflectors")
    compiled = setup.scene.compile()
    camera = geometry.view_set(setup.scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    results = [
        _measure_reflector(
            spec,
            setup.scene,
            compiled,
            (image, camera.views[0].eye),
            setup.knobs,
            context.settings,
            context.progress,
            context.studies,
        )
        for spec in setup.reflectors
    ]
    _second_bounce(results, setup, compiled, context)
    return ReflectMeasured(setup, compiled, image, results)
