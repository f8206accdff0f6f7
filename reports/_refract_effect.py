"""Refraction in ``shadefit run`` (the ``refract`` effect, issue 29; its tables:
:mod:`._refract_scene`): per glass, every refraction method measured against the exact
trace of its camera pixels' rays through the glass (:mod:`reflect._refract_errors`), the
cheapest within the budget emitted (:func:`fits.refract_part`), run on the GPU with a
GPU-rendered room map, checked in every shader target, gated and reported.

The choice is made on the room's map traced at the reference point's resolution and the
glass's own map (float64): cost is cube-map reads per pixel
(:meth:`reflect.RefractMethod.pixel_fetches`). The GPU rows measure the emitted
functions themselves against the JAX mirror on the same maps and against the reference,
which the budget bounds.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field, replace
from typing import Any

import jax.numpy as jnp
import numpy as np
from numpy.typing import NDArray

from shadefit import geometry, reflect
from shadefit.fits import (
    CHANNEL_PICKS,
    Candidate,
    Choice,
    EmittedFresnel,
    EmittedGlass,
    Language,
    ShaderPart,
    TargetAgreement,
    check_sample_function,
    choose,
    glsl_identifier,
    refract_part,
)
from shadefit.fresnel import channel_wavelengths, float64, load_glass

from ._coverage import camera_image, require_seen
from ._effect import CheckRow, ChoiceRow, Figure, RunContext, Section, table_section
from ._frame import FramePart, Shading, default_shader
from ._images import pixels_png
from ._reflect_effect import unmet
from ._refract_scene import GlassSpec, RefractSetup
from ._shader_targets import target_paragraph, target_results, target_rows

__all__ = ["RefractMeasured", "measure_refract"]

#: Samples of one glass at most (a glass filling a large camera is strided).
MAX_GLASS_SAMPLES = 1 << 15
#: A glass's entry is seen where it lies this much nearer the eye (metres) than the
#: scene's own first hit on the pixel's ray.
IN_FRONT = 1e-9
#: GPU rays that differ from the JAX mirror on the same maps by more than this angle
#: (degrees; float32 against float64) …
MIRROR_ANGLE = 1e-3
#: … may be at most this fraction (a texel boundary crossed under float32 rounding;
#: measured up to 7 % for the secant inside a box, so its rows say so rather than pass).
MIRROR_LIMIT = 2e-3


def _knob_key(knob: str) -> str:
    """``secant:2/robust:8x2`` → ``secant_2__robust_8x2`` (an NPZ array's name)."""
    return knob.replace("/", "__").replace(":", "_")


@dataclass
class GlassResult:
    """One glass measured: its samples, its reference, every candidate."""

    spec: GlassSpec
    glass_name: str
    wavelengths: tuple[float, float, float]
    eta: tuple[float, float, float]
    origin: NDArray[np.float64]
    cube_size: int
    samples: reflect.GlassSamples
    reference: reflect.GlassReference
    glass_map: reflect.CubeMap
    measured: dict[str, reflect.RefractMetrics]
    #: knob → per sample and channel: the direction read (N, 3, 3), weight, code, and
    #: the pixel's colour (N, 3)
    answers: dict[str, dict[str, NDArray[Any]]]
    choice: Choice
    #: The emitted Fresnel it weighs by (a glass of [materials]); None: Schlick from n.
    fresnel: EmittedFresnel | None = None
    #: Every ``stride``-th of the glass's pixels is sampled (1: all of them).
    stride: int = 1
    gpu: dict[str, Any] = field(default_factory=dict)

    @property
    def centre(self) -> tuple[float, float, float]:
        return geometry.glass_centre(self.spec.shape)

    @property
    def extent(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        shape, centre = self.spec.shape, np.asarray(self.centre)
        if isinstance(shape, geometry.GlassSphere):
            return np.full(3, -shape.radius), np.full(3, shape.radius)
        return np.asarray(shape.low) - centre, np.asarray(shape.high) - centre


def _samples(
    spec: GlassSpec, rays: tuple[NDArray[np.float64], NDArray[np.float64]], image: geometry.Images
) -> tuple[reflect.GlassSamples, int]:
    """The glass's camera pixels (where it is nearer than the scene's first hit), every
    k-th where there are more than :data:`MAX_GLASS_SAMPLES`, and k."""
    samples = reflect.glass_samples(spec.shape, *rays)
    entry = np.linalg.norm(samples.x - samples.origin, axis=1)
    seen = entry < image.distance.reshape(-1)[samples.pixel] - IN_FRONT
    samples = samples.subset(seen)
    require_seen(
        spec.node,
        f"glass {spec.name!r} (where the room does not hide it)",
        len(samples),
        "the glass",
    )
    stride = -(-len(samples) // MAX_GLASS_SAMPLES)
    if stride > 1:
        samples = samples.subset(slice(None, None, stride))
    return samples, stride


def _measure_glass(
    spec: GlassSpec,
    setup: RefractSetup,
    environment: geometry.CompiledScene,
    rays: tuple[NDArray[np.float64], NDArray[np.float64]],
    image: geometry.Images,
    context: RunContext,
) -> GlassResult:
    scene = setup.scene
    samples, stride = _samples(spec, rays, image)
    glass = load_glass(spec.glass)
    wavelengths = channel_wavelengths(context.settings)
    eta = tuple(float(n) for n in glass.index(np.asarray(wavelengths)))
    point = scene.point(spec.point)
    origin = np.asarray(point.position, np.float64)
    room = (np.asarray(scene.room_min, np.float64), np.asarray(scene.room_max, np.float64))
    context.progress(
        f"refract: {spec.name}: {len(samples)} camera rays through {glass.name}, "
        f"{len(setup.knobs)} candidates"
    )
    views = geometry.ViewSet(
        f"cube:{spec.point}",
        tuple(geometry.cube_views(point.position, point.cube_size)),
        environment,
    )
    room_map = reflect.cube_map(geometry.traced_set(views))
    fresnel = _emitted_fresnel(spec, context)
    reference = reflect.glass_reference(spec.shape, environment, samples, eta)
    glass_map = reflect.glass_map(spec.shape, spec.map_size)
    measured, candidates = {}, []
    answers: dict[str, dict[str, NDArray[Any]]] = {}
    for knob in setup.knobs:
        method = reflect.RefractMethod.parse(knob)
        measurement = reflect.refract_measure(
            method, glass_map, spec.shape, room_map, origin, room, samples, eta, reference, fresnel
        )
        metrics = measurement.metrics
        measured[knob] = metrics
        answers[knob] = {
            "direction": np.stack([np.asarray(a.direction) for a in measurement.channels], 1),
            "weight": np.stack([np.asarray(a.weight) for a in measurement.channels], 1),
            "code": np.stack([np.asarray(a.code) for a in measurement.channels], 1),
            "colour": measurement.colour,
        }
        candidates.append(
            Candidate(
                knob,
                {"p99_angle": metrics.p99_angle, "radiance_rmse": metrics.radiance_rmse},
                float(method.pixel_fetches()),
                (),
                metrics.as_dict(),
            )
        )
    return GlassResult(
        spec,
        glass.name,
        wavelengths,
        eta,  # type: ignore[arg-type]
        origin,
        point.cube_size,
        samples,
        reference,
        glass_map,
        measured,
        answers,
        choose(candidates, spec.budget),
        fresnel,
        stride,
    )


def _made_of(r: GlassResult) -> str:
    """``borosilicate crown`` (weighed by Schlick from n) or ``borosilicate crown
    (material crown: fresnel_bk7, lazanyi_int)``."""
    if r.fresnel is None:
        return r.glass_name
    return f"{r.glass_name} (material {r.spec.material}: {r.fresnel.function}, {r.fresnel.model})"


def _emitted_fresnel(spec: GlassSpec, context: RunContext) -> EmittedFresnel | None:
    """The fresnel effect's emitted function for the glass's ``[materials]`` entry (its
    chosen model and parameters), or None for a glass weighed by Schlick from n."""
    if not spec.material:
        return None
    measured = context.measured.get("fresnel")
    if measured is None:  # the scene reader requires fresnel in effects
        raise RuntimeError(f"glass {spec.name!r}: the fresnel effect was not measured first")
    for item, emitted in zip(measured.setup.items, measured.emitted, strict=True):
        if item.name == spec.material:
            if f"fresnel_{emitted.identifier}" != spec.fresnel:
                raise RuntimeError(
                    f"glass {spec.name!r} calls {spec.fresnel}, but material "
                    f"{spec.material!r} emits fresnel_{emitted.identifier}"
                )
            return EmittedFresnel.of(spec.fresnel, emitted.fits[0])
    raise RuntimeError(f"glass {spec.name!r}: no material {spec.material!r} was fitted")


@dataclass
class RefractMeasured:
    setup: RefractSetup
    compiled: geometry.CompiledScene
    camera: geometry.Images
    glasses: list[GlassResult]
    effect: str = "refract"
    agreements: list[TargetAgreement] = field(default_factory=list)  # further targets

    @property
    def failures(self) -> list[str]:
        return [unmet(r.spec.name, r.choice) for r in self.glasses if r.choice.chosen is None]

    def emitted(self, r: GlassResult) -> reflect.RefractMethod:
        return reflect.RefractMethod.parse(r.choice.emitted.knob)

    def _items(self) -> list[EmittedGlass]:
        scene = self.setup.scene
        items = []
        for r in self.glasses:
            m = r.measured[r.choice.emitted.knob]
            low, high = r.extent
            items.append(
                EmittedGlass(
                    r.spec.name,
                    r.glass_name,
                    r.spec.point,
                    tuple(float(v) for v in r.origin),  # type: ignore[arg-type]
                    scene.room_min,
                    scene.room_max,
                    r.centre,
                    tuple(float(v) for v in low),  # type: ignore[arg-type]
                    tuple(float(v) for v in high),  # type: ignore[arg-type]
                    r.eta,
                    self.emitted(r),
                    r.spec.map_size,
                    f"p99 {m.p99_angle:.3g} deg, radiance RMSE {m.radiance_rmse:.3g} "
                    f"(traced maps, {len(r.samples)} camera rays)",
                    r.spec.fresnel,
                )
            )
        return items

    def shader(self, context: RunContext) -> ShaderPart:
        return refract_part(self._items(), context.glsl)

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        from shadefit import glrun

        context.progress("refract: running the emitted refractions on the GPU")
        environment = self.compiled.without_reflectors()
        rows: list[CheckRow] = []
        for r in self.glasses:
            spec, s = r.spec, r.samples
            point = self.setup.scene.point(spec.point)
            views = geometry.ViewSet(
                f"cube:{spec.point}",
                tuple(geometry.cube_views(point.position, point.cube_size)),
                environment,
            )
            gpu_map = reflect.cube_map(geometry.gpu_set(views))
            name = f"refract_{glsl_identifier(spec.name)}"
            cubes = {
                "sf_glass": np.asarray(r.glass_map.rgba, np.float32),
                "sf_environment": np.asarray(gpu_map.rgba, np.float32),
            }
            inputs = [s.x, s.normal, s.view]
            method = self.emitted(r)
            low, high = r.extent
            rays, disagree, angles = [], 0.0, []
            with float64():
                for c, pick in enumerate(CHANNEL_PICKS):
                    gpu = glrun.render_samples(
                        glsl,
                        f"{name}_ray(sf_glass, sf_environment, a, b, c, vec3({pick}))",
                        inputs,
                        cubes=cubes,
                        name=f"{name}_ray",
                    ).astype(np.float64)
                    rays.append(gpu)
                    mirror = reflect.refract_lookup(
                        method,
                        r.glass_map,
                        jnp.asarray(r.centre),
                        (jnp.asarray(low), jnp.asarray(high)),
                        gpu_map,
                        jnp.asarray(r.origin),
                        (
                            jnp.asarray(self.setup.scene.room_min),
                            jnp.asarray(self.setup.scene.room_max),
                        ),
                        jnp.asarray(s.x),
                        jnp.asarray(s.view),
                        jnp.asarray(s.normal),
                        r.eta[c],
                        reflect.channel_reflectance(r.fresnel, r.eta[c], c),
                    )
                    off = reflect.angles_between(gpu[:, :3], np.asarray(mirror.direction))
                    disagree = max(disagree, float(np.mean(off > MIRROR_ANGLE)))
                    out = ~r.reference.trapped[:, c]
                    angles.append(
                        reflect.angles_between(gpu[out, :3], r.reference.hit[out, c] - r.origin)
                    )
            colour = glrun.render_samples(
                glsl,
                f"vec4({name}(sf_glass, sf_environment, a, b, c), 1.0)",
                inputs,
                cubes=cubes,
                name=name,
            ).astype(np.float64)[:, :3]
            angle = np.concatenate(angles)
            p99 = float(np.percentile(angle, 99)) if angle.size else 0.0
            rmse = float(np.sqrt(np.mean((colour - r.reference.colour) ** 2)))
            finite = bool(np.all(np.isfinite(colour)) and all(np.isfinite(g).all() for g in rays))
            r.gpu = {
                "cubes": cubes,  # for the frame (not in results.json)
                "function": name,
                "p99_angle": p99,
                "radiance_rmse": rmse,
                "mirror_disagreement": disagree,
                "colour": colour,
                "rays": np.stack(rays, axis=1),
            }
            knob = r.choice.emitted.knob
            for check, measured, limit in (
                ("finite", 0.0 if finite else np.inf, 0.0),
                ("mirror", disagree, MIRROR_LIMIT),
                ("p99_angle", p99, spec.budget["p99_angle"]),
                ("radiance_rmse", rmse, spec.budget["radiance_rmse"]),
            ):
                rows.append(CheckRow(self.effect, spec.name, knob, name, check, measured, limit))
            if self.setup.targets:
                context.progress(f"refract: {name} in {', '.join(self.setup.targets)}")
                mine = self._check_targets(r, name, cubes, inputs, rays[1], colour, context)
                self.agreements += mine
                rows += target_rows(self.effect, mine)
        return rows

    def _check_targets(
        self,
        r: GlassResult,
        name: str,
        cubes: dict[str, NDArray[np.float32]],
        inputs: list[NDArray[np.float64]],
        ray: NDArray[np.float64],
        colour: NDArray[np.float64],
        context: RunContext,
    ) -> list[TargetAgreement]:
        """The glass's ray (the green channel's) and colour functions in every further
        target, on the same maps and samples as the GLSL's."""

        def maps(language: Language) -> str:
            return (
                f"{language.texture_argument('sf_glass', cube=True)}, "
                f"{language.texture_argument('sf_environment', cube=True)}"
            )

        calls = {
            "ray": (
                f"{name}_ray",
                lambda L: f"{name}_ray({maps(L)}, a, b, c, {L.float3}({CHANNEL_PICKS[1]}))",
                ray,
            ),
            "colour": (
                name,
                lambda L: f"{L.type_name('vec4')}({name}({maps(L)}, a, b, c), 1.0)",
                np.concatenate([colour, np.ones((len(colour), 1))], axis=1),
            ),
        }
        out = []
        for function, call, glsl_value in calls.values():
            out += check_sample_function(
                context.target_files,
                self.setup.targets,
                function,
                call,
                inputs,
                glsl_value,
                item=r.spec.name,
                candidate=r.choice.emitted.knob,
                cubes=cubes,
                branching=True,
            )
        return out

    def frame_parts(self, glsl: str, context: RunContext) -> list[FramePart]:
        """Every glass's pixels in the frame (:mod:`._frame`), drawn over the scene: the
        exact colour of its reference, the emitted ``refract_<glass>`` with its own map
        and the GPU's room map (after the GPU checks, which drew both), and the engine
        default (classical refraction weighed by Schlick with F0 from n)."""
        defaults = [
            replace(item, method=reflect.RefractMethod.parse("classical"), fresnel="")
            for item in self._items()
        ]
        default_glsl = default_shader([refract_part(defaults, context.glsl)], {}, context)
        parts = []
        for r in self.glasses:
            if not r.gpu:
                continue
            s = r.samples
            name = r.gpu["function"]
            call = f"vec4({name}(sf_glass, sf_environment, a, b, c), 1.0)"
            parts.append(
                FramePart(
                    self.effect,
                    r.spec.name,
                    s.pixel,
                    r.reference.colour,
                    Shading(glsl, call, cubes=r.gpu["cubes"]),
                    Shading(default_glsl, call, cubes=r.gpu["cubes"]),
                    notes={
                        "reference": "every pixel's ray traced per channel through the glass "
                        "(Snell, total internal reflections, exact Fresnel per polarisation) "
                        "and the room in float64",
                        "pixels": len(s),
                        "every_nth_pixel": r.stride,  # > 1: the frame draws those alone
                    },
                    overlay=(s.x, s.normal, s.view),
                )
            )
        return parts

    # -- outputs -----------------------------------------------------------------------
    def _npz(self, r: GlassResult) -> bytes:
        s, ref = r.samples, r.reference
        arrays: dict[str, NDArray[Any]] = {
            "origin": r.origin,
            "eta": np.asarray(r.eta),
            "wavelength_nm": np.asarray(r.wavelengths),
            "eye": s.origin,
            "view": s.view,
            "x": s.x,
            "normal": s.normal,
            "pixel": s.pixel,
            "reflectance": ref.reflectance,
            "reflected": ref.reflected,
            "transmittance": ref.transmittance,
            "exit_point": ref.exit_point,
            "exit_direction": ref.exit_direction,
            "hit": ref.hit,
            "transmitted": ref.transmitted,
            "bounces": ref.bounces,
            "trapped": ref.trapped,
            "colour": ref.colour,
        }
        for knob, answer in r.answers.items():
            for key, value in answer.items():
                arrays[f"{key}_{_knob_key(knob)}"] = value
        if r.gpu:
            arrays["colour_gpu"] = r.gpu["colour"]
            arrays["rays_gpu"] = r.gpu["rays"]  # (N, channel, direction + weight)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return buffer.getvalue()

    def _images(self, r: GlassResult) -> bytes:
        """The glass's pixels over the camera's traced image: the exact colour,
        classical refraction, the chosen method as the GPU drew it, and the largest
        channel of its error."""
        truth = r.reference.colour
        chosen = r.gpu["colour"] if r.gpu else r.answers[r.choice.emitted.knob]["colour"]
        colours = [truth]
        if "classical" in r.answers:
            colours.append(r.answers["classical"]["colour"])
        colours.append(chosen)
        return pixels_png(
            self.camera.radiance,
            r.samples.pixel,
            colours,
            np.max(np.abs(chosen - truth), axis=1),
            max(r.spec.budget["radiance_rmse"], 1e-6),
        )

    def _figures(self) -> list[Figure]:
        return [
            Figure(
                f"refract_{glsl_identifier(r.spec.name)}_images.png",
                self._images(r),
                f"{r.spec.name}: the exact trace through the glass (reflection and the three "
                "channels' transmission), classical refraction, the chosen "
                f"{r.choice.emitted.knob} as the GPU drew it, then the largest channel of its "
                f"error (white: {r.spec.budget['radiance_rmse']:g} or more).",
                f"Refraction through {r.spec.name}: reference, classical, chosen, error",
            )
            for r in self.glasses
        ]

    def summary_rows(self) -> list[str]:
        lines = [
            "",
            "| glass | made of | point | budget p99° / RMSE | chosen | reads | p99° (GPU) "
            "| radiance RMSE (GPU) | internal reflections |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in self.glasses:
            knob = r.choice.emitted.knob
            lines.append(
                f"| {r.spec.name} | {_made_of(r)} | {r.spec.point} | "
                f"{r.spec.budget['p99_angle']:g} / {r.spec.budget['radiance_rmse']:g} | {knob}"
                f"{'' if r.choice.chosen else ' (none meets)'} "
                f"| {self.emitted(r).pixel_fetches()} "
                f"| {r.gpu.get('p99_angle', float('nan')):.3g} "
                f"| {r.gpu.get('radiance_rmse', float('nan')):.3g} "
                f"| {r.measured[knob].internal:.1%} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        return [
            ChoiceRow(
                self.effect,
                r.spec.name,
                f"p99 {r.spec.budget['p99_angle']:g}°, "
                f"radiance RMSE {r.spec.budget['radiance_rmse']:g}",
                r.choice.emitted.knob,
                r.choice.chosen is not None,
                f"{self.emitted(r).pixel_fetches()} cube-map reads",
                f"p99 {r.gpu.get('p99_angle', float('nan')):.3g}°, radiance RMSE "
                f"{r.gpu.get('radiance_rmse', float('nan')):.3g} (GPU)",
            )
            for r in self.glasses
        ]

    def results(self) -> dict[str, Any]:
        glasses = {}
        for r in self.glasses:
            shape = r.spec.shape
            glasses[r.spec.name] = {
                "glass": r.spec.glass,
                "glass_name": r.glass_name,
                "material": r.spec.material or None,
                "fresnel": (
                    {"function": r.fresnel.function, "model": r.fresnel.model}
                    if r.fresnel
                    else {"function": None, "model": "schlick_from_n"}
                ),
                "shape": {"sphere": {"centre": list(shape.centre), "radius": shape.radius}}
                if isinstance(shape, geometry.GlassSphere)
                else {"box": {"min": list(shape.low), "max": list(shape.high)}},
                "eta": list(r.eta),
                "channel_wavelengths_nm": list(r.wavelengths),
                "point": r.spec.point,
                "cube_size": r.cube_size,
                "map_size": r.spec.map_size,
                "samples": len(r.samples),
                "budget": r.spec.budget.as_dict(),
                "chosen": r.choice.chosen.knob if r.choice.chosen else None,
                "emitted": r.choice.emitted.knob,
                "candidates": {
                    k: {"reads": reflect.RefractMethod.parse(k).pixel_fetches(), **m.as_dict()}
                    for k, m in r.measured.items()
                },
                "gpu": {
                    k: v
                    for k, v in r.gpu.items()
                    if k in ("function", "p99_angle", "radiance_rmse", "mirror_disagreement")
                },
                "samples_file": f"refract_{glsl_identifier(r.spec.name)}.npz",
            }
        return {
            "codes": reflect.REFRACT_CODES,
            "glasses": glasses,
            "targets": target_results(self.agreements, self.setup.targets),
        }

    def section(self, glsl: str, rows: Any, context: RunContext) -> Section:
        files = [
            (f"refract_{glsl_identifier(r.spec.name)}.npz", self._npz(r)) for r in self.glasses
        ]
        head = [
            "glass",
            "knob",
            "reads",
            "p99 °",
            "max °",
            "radiance RMSE",
            "of it: weights / reads",
            "transmitted RMSE",
            "codes ≠ 0",
            "",
        ]
        table = []
        for r in self.glasses:
            for k, m in r.measured.items():
                candidate = next(c for c in r.choice.candidates if c.knob == k)
                mark = (
                    "chosen"
                    if k == r.choice.emitted.knob
                    else ("meets" if r.choice.meets(candidate) else "")
                )
                table.append(
                    [
                        r.spec.name,
                        k,
                        reflect.RefractMethod.parse(k).pixel_fetches(),
                        f"{m.p99_angle:.3g}",
                        f"{m.max_angle:.3g}",
                        f"{m.radiance_rmse:.3g}",
                        f"{m.weights_rmse:.3g} / {m.lookup_rmse:.3g}",
                        f"{m.transmitted_rmse:.3g}",
                        f"{m.fallbacks:.2%}",
                        mark,
                    ]
                )
            if r.gpu:
                table.append(
                    [
                        r.spec.name,
                        f"{r.choice.emitted.knob} on the GPU",
                        self.emitted(r).pixel_fetches(),
                        f"{r.gpu['p99_angle']:.3g}",
                        "",
                        f"{r.gpu['radiance_rmse']:.3g}",
                        "",
                        "",
                        "",
                        f"mirror {r.gpu['mirror_disagreement']:.2%}",
                    ]
                )
        paragraphs = [
            "Each glass's camera pixels are traced exactly through it: per channel (its own "
            "index: dispersion), Snell's law at both interfaces, total internal reflections "
            f"followed up to {reflect.REFERENCE_INTERNAL}, the exact dielectric Fresnel per "
            "polarisation, the reflected and exit rays traced through the room (the scene "
            "without the glass and the reflectors). Every method reads the glass's own map "
            "(outward normal and distance from its centre) for the exit and the room's map "
            "traced from the reference point for the environment, weighted by Schlick with "
            "F0 from n or, for a glass made of a [materials] glass, by that material's "
            "emitted Fresnel (the fresnel effect's choice) at both interfaces. "
            "Angles: between the direction a channel's ray reads the room's map in and the "
            "exit ray's true hit, seen from the reference point. Cost: cube-map reads per "
            "pixel (three channels and the reflection). The glass is not in the room's "
            "shapes: the other effects' maps leave it out; the frame draws it over the scene.",
        ]
        for r in self.glasses:
            m = r.measured[r.choice.emitted.knob]
            paragraphs.append(
                f"{r.spec.name} ({_made_of(r)}, n {', '.join(f'{e:.4f}' for e in r.eta)} at "
                f"{', '.join(f'{w:.0f}' for w in r.wavelengths)} nm; point {r.spec.point}, "
                f"{r.cube_size}² room map, {r.spec.map_size}² glass map, {len(r.samples)} rays): "
                f"chosen {r.choice.emitted.knob}; {m.internal:.1%} of the pixels are totally "
                f"reflected inside at least once, {m.trapped:.1%} stay inside (the reference)."
                + (
                    f" On the GPU: p99 {r.gpu['p99_angle']:.3g}°, radiance RMSE "
                    f"{r.gpu['radiance_rmse']:.3g}; {r.gpu['mirror_disagreement']:.2%} of the "
                    f"rays differ from the JAX mirror by more than {MIRROR_ANGLE:g}°."
                    if r.gpu
                    else ""
                )
            )
        results = self.results()
        if self.setup.targets:
            paragraphs.append(target_paragraph(results["targets"], "ray and colour functions"))
        return table_section(
            "Refraction: distance impostors of the glass and the room against the exact trace",
            paragraphs,
            head,
            table,
            self._figures(),
            results,
            files,
        )


def preflight_refract(setup: RefractSetup) -> None:
    """Refuse, before any effect measures, a glass the camera does not see (the
    camera's trace is memoised: the measurement reads it back)."""
    image = camera_image(setup.scene)
    assert setup.scene.camera is not None
    rays = geometry.view_rays(geometry.camera_view(setup.scene.camera))
    for spec in setup.glasses:
        _samples(spec, rays, image)


def measure_refract(setup: RefractSetup, context: RunContext) -> RefractMeasured:
    """Trace the camera, then measure every glass's candidates."""
    context.progress(f"refract: tracing the camera for {len(setup.glasses)} glasses")
    compiled = setup.scene.compile()
    camera = geometry.view_set(setup.scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    assert setup.scene.camera is not None
    origins, directions = geometry.view_rays(geometry.camera_view(setup.scene.camera))
    environment = compiled.without_reflectors()
    results = [
        _measure_glass(spec, setup, environment, (origins, directions), image, context)
        for spec in setup.glasses
    ]
    return RefractMeasured(setup, compiled, image, results)
