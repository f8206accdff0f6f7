"""Thesis III in ``shadefit run`` (the ``clustering`` effect): per receiver, every
solid-angle variant at every cluster count measured against the sum over every texel
of the cube map with its exact solid angle from the shaded point, the cheapest within
the budget emitted (:func:`fits.clustering_part`) next to the Fresnel functions its
glossy lobe multiplies by, run on the GPU with the GPU's own reduction of a
GPU-rendered cube map, gated and reported.

The choice is made on the cube map traced at the reference point's resolution (what
the GPU renders, in float64): cost is texture reads per pixel (clusters × reads per
cluster, deterministic, what the shader's time scales with). The GPU rows then measure
the emitted functions themselves: the reduction against the JAX reduction of the same
texels, the shading against the JAX mirror on the same clusters, and the errors against
the reference, which the budget bounds.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shadefit import clustering, geometry
from shadefit.clustering import knob, parse_knob
from shadefit.data.memo import memoised
from shadefit.fits import (
    Candidate,
    Choice,
    EmittedReceiver,
    Language,
    SampleCall,
    ShaderPart,
    TargetAgreement,
    check_sample_function,
    choose,
    clustering_part,
    glsl_identifier,
)
from shadefit.fresnel import ColourSettings, float64, load_metal, rgb_reflectance

from ._clustering_scene import ClusteringSetup, Receiver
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
from ._images import crop_box, panels_png
from ._knob_figures import knob_pareto_png, knob_study_png
from ._shader_targets import target_paragraph, target_results, target_rows

__all__ = ["ClusteringMeasured", "measure_clustering"]

#: The subpackages whose code computes this effect's studies (memo keys).
_CODE = ("reports", "clustering", "geometry", "fresnel")

#: Cluster-texture reads per cluster of each variant's loop (the cost's factor).
VARIANT_READS = {"classical": 2, "point": 2, "disc": 2, "oriented": 3}
#: Shaded points of one receiver at most (its camera pixels on a regular stride).
MAX_RECEIVER_SAMPLES = 192
#: The frame's reference (:func:`clustering.frame_reference`, another map and refinement)
#: and the effect's converged one agree to this relative mean difference at the pixels
#: they share, or the run stops: a larger one means one of them has not converged.
FRAME_AGREEMENT = 0.02
#: The offset study: shaded points at ``o + s·h·u`` (``h`` the distance from ``o`` to
#: the nearest wall, ``u`` uniform), with uniform normals, at these ``s``.
STUDY_OFFSETS = (0.0, 0.3, 0.6, 0.85)
STUDY_POINTS = 48
STUDY_SEED = 2012
#: The prototype's scene: the box [−1, 1]³ with six constant walls, ``o`` at its centre.
BOX_RADIANCE = (
    (1.0, 0.9, 0.8),
    (0.2, 0.25, 0.3),
    (0.9, 0.9, 1.0),
    (0.3, 0.25, 0.2),
    (0.6, 0.6, 0.6),
    (0.1, 0.1, 0.1),
)
BOX_SIZE = 128
BOX_SIDES = (4, 8)
BOX_POINTS = 256
#: The glossy lobe study: the receiver's lobe family at these parameters, on this many
#: of its points.
LOBE_STUDY = {"ggx": (0.05, 0.1, 0.2, 0.4, 0.7, 1.0), "phong": (8.0, 32.0, 128.0, 512.0)}
LOBE_STUDY_POINTS = 48
#: The visibility reference: a cube map of this resolution traced at each of this many
#: of a diffuse receiver's points.
VISIBILITY_SIZE = 32
VISIBILITY_POINTS = 96
#: The image panels are scaled up (nearest) to at least this many pixels high.
PANEL_HEIGHT = 160
#: The exact Fresnel reflectance is tabulated at this many cosines for the JAX sums.
FRESNEL_TABLE = 1025
#: The GPU's reduction may differ from the JAX one on the same texels by this much
#: (relative to the largest value of each quantity; float32 sums, about 2e-4 measured).
REDUCTION_LIMIT = 1e-3
#: The emitted shading may differ from the JAX mirror on the same clusters by this much
#: (relative to the largest value; about 2e-5 measured).
MIRROR_LIMIT = 1e-4
#: The reference is refined until its last refinement moves it by at most this share
#: of the receiver's budget (issue 25: a tenth).
REFERENCE_SHARE = 0.1
#: Irradiance below this (relative to the largest of the receiver) is not divided by.
IRRADIANCE_FLOOR = 1e-6


def reads(text: str) -> int:
    variant, side = parse_knob(text)
    return clustering.cluster_count(side) * VARIANT_READS[variant]


def errors(
    estimate: NDArray[np.float64], reference: NDArray[np.float64], glossy: bool
) -> dict[str, float]:
    """The metrics of ``estimate`` against ``reference`` ``(N, 3)``: mean and max relative
    irradiance error (of the RGB vector's length), or the RMSE and max absolute error of
    the reflected radiance."""
    if glossy:
        difference = estimate - reference
        return {
            "glossy_rmse": float(np.sqrt(np.mean(difference**2))),
            "glossy_max": float(np.max(np.abs(difference))),
        }
    size = np.linalg.norm(reference, axis=1)
    floor = IRRADIANCE_FLOOR * max(float(size.max(initial=0.0)), 1e-30)
    relative = np.linalg.norm(estimate - reference, axis=1) / np.maximum(size, floor)
    return {
        "irradiance_error": float(np.mean(relative)),
        "irradiance_max": float(np.max(relative)),
    }


@dataclass
class ReceiverResult:
    """One receiver measured: its points, every candidate and the studies."""

    spec: Receiver
    origin: NDArray[np.float64]
    cube_size: int
    pixel: NDArray[np.int64]
    stride: int
    x: NDArray[np.float64]
    normal: NDArray[np.float64]
    view: NDArray[np.float64]  # towards the eye
    #: The budget's reference: the irradiance (diffuse) or reflected radiance (glossy)
    #: the map stores, without the map's discretisation (:func:`clustering.converged_reference`).
    reference: NDArray[np.float64]
    texel_sum: NDArray[np.float64]  # the per-texel sum over the map itself
    refinement: clustering.ConvergedReference
    estimates: dict[str, NDArray[np.float64]]
    measured: dict[str, dict[str, float]]
    choice: Choice
    baseline: dict[str, float]  # the non-localized baseline's metrics
    lobes: dict[str, dict[str, float]]  # glossy: lobe setting → chosen and reference
    visibility: dict[str, float]  # diffuse: against the traced irradiance
    gpu: dict[str, Any] = field(default_factory=dict)

    @property
    def emitted(self) -> str:
        return self.choice.emitted.knob

    @property
    def parts(self) -> dict[str, float]:
        """The chosen knob's error in the budget's metric, split: the map's own
        discretisation (its per-texel sum against the reference: a finer map fixes it) and
        the clustering's (the estimate against the per-texel sum: more clusters or another
        variant fix it), beside the total the budget bounds."""
        metric, glossy = self.spec.metric, self.spec.lobe.glossy
        return {
            "map": errors(self.texel_sum, self.reference, glossy)[metric],
            "clustering": errors(self.estimates[self.emitted], self.texel_sum, glossy)[metric],
            "total": self.measured[self.emitted][metric],
        }


def _fresnel_table(metal: str, settings: ColourSettings) -> clustering.FresnelTable:
    cos = np.linspace(0.0, 1.0, FRESNEL_TABLE)
    with float64():
        rgb = np.asarray(rgb_reflectance(load_metal(metal).constants, cos, settings))
    return clustering.FresnelTable(rgb)


def _camera_points(
    image: geometry.Images,
    eye: NDArray[np.float64],
    shape_id: int,
    most: int | None = MAX_RECEIVER_SAMPLES,
) -> tuple[NDArray[np.int64], int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The receiver's camera pixels on the finest regular stride (from the one its pixel
    count asks for) that keeps at most ``most`` (None: every pixel): pixel indices,
    stride, points, normals, views."""
    mask = image.shape == shape_id
    count = int(mask.sum())
    stride = 1
    while most and count and -(-count // (stride * stride)) > most:
        stride += 1
    while most and np.count_nonzero(mask[::stride, ::stride]) > most:
        stride += 1  # the grid's rounding kept a few more
    chosen = np.zeros_like(mask)
    chosen[::stride, ::stride] = mask[::stride, ::stride]
    pixel = np.flatnonzero(chosen.reshape(-1))
    x = image.position.reshape(-1, 3)[pixel]
    n = image.normal.reshape(-1, 3)[pixel]
    v = eye - x
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    n = np.where(np.sum(n * v, axis=1, keepdims=True) < 0, -n, n)  # the side the eye sees
    return pixel, stride, x, n, v


def _texels(
    environment: geometry.CompiledScene, position: tuple[float, float, float], size: int
) -> clustering.CubeTexels:
    views = geometry.ViewSet("cube", tuple(geometry.cube_views(position, size)), environment)
    return clustering.cube_texels(geometry.traced_set(views), position)


def _shade(
    spec: Receiver,
    knob_text: str,
    clusters: clustering.Clusters,
    x: NDArray[np.float64],
    normal: NDArray[np.float64],
    view: NDArray[np.float64],
    table: clustering.FresnelTable | None,
) -> NDArray[np.float64]:
    variant, _ = parse_knob(knob_text)
    return clustering.shade(variant, spec.lobe, clusters, x, normal, view, table)


def _measure_receiver(
    spec: Receiver,
    texels: clustering.CubeTexels,
    clusters: dict[int, clustering.Clusters],
    environment: geometry.CompiledScene,
    camera: tuple[geometry.Images, NDArray[np.float64]],
    shape_id: int,
    knobs: Sequence[str],
    settings: ColourSettings,
    progress: Any,
    studies: bool = True,
) -> ReceiverResult:
    image, eye = camera
    pixel, stride, x, normal, view = _camera_points(image, eye, shape_id)
    require_seen(spec.node, f"receiver {spec.shape!r}", len(pixel))
    progress(f"clustering: {spec.shape}: {len(pixel)} points, {len(knobs)} candidates")
    table = _fresnel_table(spec.metal, settings) if spec.lobe.glossy else None
    texel_sum = clustering.texel_reference(texels, spec.lobe, x, normal, view, table)
    progress(f"clustering: {spec.shape}: the reference, refined at the map's edge texels")
    glossy, metric = spec.lobe.glossy, spec.metric
    refinement = clustering.converged_reference(
        environment,
        texels,
        spec.lobe,
        x,
        normal,
        view,
        table,
        lambda a, b: errors(a, b, glossy)[metric],
        spec.budget[metric] * REFERENCE_SHARE,
    )
    reference = refinement.value
    estimates, measured, candidates = {}, {}, []
    for k in knobs:
        variant, side = parse_knob(k)
        value = _shade(spec, k, clusters[side], x, normal, view, table)
        metrics = errors(value, reference, spec.lobe.glossy)
        estimates[k], measured[k] = value, metrics
        candidates.append(
            Candidate(
                k,
                {spec.metric: metrics[spec.metric]},
                float(reads(k)),
                (float(clustering.VARIANTS.index(variant)),),
                metrics,
            )
        )
    choice = choose(candidates, spec.budget)
    baseline: dict[str, float] = {}
    lobes: dict[str, dict[str, float]] = {}
    visibility: dict[str, float] = {}
    emitted = choice.emitted.knob
    variant, side = parse_knob(emitted)
    if not spec.lobe.glossy:
        baseline = errors(clustering.sh_irradiance(texels, normal), reference, False)
    if not spec.lobe.glossy and studies:
        progress(f"clustering: {spec.shape}: tracing the irradiance with visibility")
        step = max(1, -(-len(x) // VISIBILITY_POINTS))
        traced = clustering.traced_irradiance(
            environment, x[::step], normal[::step], VISIBILITY_SIZE
        )
        visibility = {
            "points": float(len(traced)),
            "reference_error": errors(reference[::step], traced, False)["irradiance_error"],
            "chosen_error": errors(estimates[emitted][::step], traced, False)["irradiance_error"],
        }
    elif spec.lobe.glossy:
        baseline = errors(
            _shade(spec, knob("classical", side), clusters[side], x, normal, view, table),
            reference,
            True,
        )
    if spec.lobe.glossy and studies:
        progress(f"clustering: {spec.shape}: the lobe study")
        step = max(1, -(-len(x) // LOBE_STUDY_POINTS))
        few = (x[::step], normal[::step], view[::step])
        for parameter in LOBE_STUDY.get(spec.lobe.kind, ()):
            lobe = clustering.Lobe(spec.lobe.kind, parameter)
            truth = clustering.texel_reference(texels, lobe, *few, table)
            value = clustering.shade(variant, lobe, clusters[side], *few, table)
            classical = clustering.shade("classical", lobe, clusters[side], *few, table)
            lobes[lobe.name] = {
                "chosen": errors(value, truth, True)["glossy_rmse"],
                "classical": errors(classical, truth, True)["glossy_rmse"],
                "reference_mean": float(np.mean(truth)),
            }
    return ReceiverResult(
        spec,
        texels.origin,
        texels.size,
        pixel,
        stride,
        x,
        normal,
        view,
        reference,
        texel_sum,
        refinement,
        estimates,
        measured,
        choice,
        baseline,
        lobes,
        visibility,
    )


def _offset_study(
    texels: clustering.CubeTexels,
    clusters: dict[int, clustering.Clusters],
    environment: geometry.CompiledScene,
    room: tuple[NDArray[np.float64], NDArray[np.float64]],
    knobs: Sequence[str],
) -> dict[str, list[float]]:
    """Mean relative irradiance error of every knob over random points at each offset
    of :data:`STUDY_OFFSETS` from the reference point, with random normals (the points
    the reference point cannot see left out); kept by :mod:`shadefit.data.memo`."""
    return memoised(
        "reports.clustering_offsets",
        (texels, clusters, environment, room, tuple(knobs), STUDY_OFFSETS, STUDY_POINTS),
        lambda: _offsets(texels, clusters, environment, room, knobs),
        code=_CODE,
    )


def _offsets(
    texels: clustering.CubeTexels,
    clusters: dict[int, clustering.Clusters],
    environment: geometry.CompiledScene,
    room: tuple[NDArray[np.float64], NDArray[np.float64]],
    knobs: Sequence[str],
) -> dict[str, list[float]]:
    o = texels.origin
    h = float(min(np.min(o - room[0]), np.min(room[1] - o)))
    rng = np.random.default_rng(STUDY_SEED)
    out: dict[str, list[float]] = {k: [] for k in knobs}
    out["sh9"] = []
    for s in STUDY_OFFSETS:
        u = rng.normal(size=(STUDY_POINTS, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        n = rng.normal(size=(STUDY_POINTS, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        x = o + s * h * u
        if s > 0:
            towards = x - o
            distance = np.linalg.norm(towards, axis=1)
            hit = geometry.trace(environment, o, towards / distance[:, None])
            keep = hit.t > distance
            x, n = x[keep], n[keep]
        reference = clustering.texel_reference(texels, clustering.Lobe("diffuse"), x, n)
        for k in knobs:
            variant, side = parse_knob(k)
            value = clustering.shade(variant, clustering.Lobe("diffuse"), clusters[side], x, n)
            out[k].append(errors(value, reference, False)["irradiance_error"])
        out["sh9"].append(
            errors(clustering.sh_irradiance(texels, n), reference, False)["irradiance_error"]
        )
    return out


def box_study() -> dict[str, Any]:
    """The prototype's measurement, against Lambert's closed form: mean relative
    irradiance error of every variant at :data:`BOX_SIDES` over random points at each
    offset ``s`` (``|x| = s``) with random normals, in the box [−1, 1]³. It depends on no
    scene: computed once per version (:mod:`shadefit.data.memo`)."""
    key = (BOX_RADIANCE, BOX_SIZE, BOX_SIDES, BOX_POINTS, STUDY_OFFSETS, STUDY_SEED)
    return memoised("reports.clustering_box_study", key, _box_study, code=_CODE)


def _box_study() -> dict[str, Any]:
    texels = clustering.box_texels(1.0, BOX_RADIANCE, BOX_SIZE)
    clusters = {side: clustering.reduce(texels, side) for side in BOX_SIDES}
    rng = np.random.default_rng(STUDY_SEED)
    series: dict[str, list[float]] = {}
    for s in STUDY_OFFSETS:
        u = rng.normal(size=(BOX_POINTS, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        n = rng.normal(size=(BOX_POINTS, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        x = s * u
        exact = clustering.box_irradiance(1.0, BOX_RADIANCE, x, n)
        for side in BOX_SIDES:
            for variant in clustering.VARIANTS:
                value = clustering.shade(variant, clustering.Lobe("diffuse"), clusters[side], x, n)
                series.setdefault(knob(variant, side), []).append(
                    errors(value, exact, False)["irradiance_error"]
                )
        series.setdefault("sh9", []).append(
            errors(clustering.sh_irradiance(texels, n), exact, False)["irradiance_error"]
        )
    return {
        "offsets": list(STUDY_OFFSETS),
        "points": BOX_POINTS,
        "radiance": BOX_RADIANCE,
        "cube_size": BOX_SIZE,
        "irradiance_error": series,
    }


VARIANT_COLOURS = {
    "classical": "#7f7f7f",
    "point": "#1f77b4",
    "disc": "#2ca02c",
    "oriented": "#d62728",
    "sh9": "#9467bd",
}


def _shading_call(function: str) -> SampleCall:
    """A receiver's shading function as a sample call (``vec4(f(clusters, a, b, c), 1)``)."""

    def call(language: Language) -> str:
        return f"{language.type_name('vec4')}({function}(sf_clusters, a, b, c), 1.0)"

    return call


def _reduction_in_targets(
    texels: clustering.CubeTexels,
    side: int,
    texture: NDArray[np.float32],
    files: Mapping[str, str],
    targets: Sequence[str],
    point: str,
) -> list[TargetAgreement]:
    """``sf_cluster_reduce`` in every target over every texel of the cluster texture, on
    the textures the GPU's pass reads, against that pass (``texture``) and the float64
    reduction."""
    height, width = texture.shape[:2]
    columns, rows = np.meshgrid(np.arange(width), np.arange(height))
    pixels = np.stack([columns.ravel(), rows.ravel(), np.zeros(columns.size)], axis=1)

    def call(language: Language) -> str:
        integer = language.type_name("int")
        return (
            f"sf_cluster_reduce(sf_radiance, sf_position, sf_normal, {texels.size}, {side}, "
            f"{language.vector(np.asarray(texels.origin), False)}, "
            f"{language.type_name('ivec2')}({integer}(a.x), {integer}(a.y)))"
        )

    reference = clustering.clusters_texture(clustering.reduce(texels, side), side)
    return check_sample_function(
        files,
        targets,
        "sf_cluster_reduce",
        call,
        [pixels.astype(np.float64)],
        texture.reshape(-1, 4),
        item=point,
        candidate=f"side {side}",
        textures=clustering.reduction_textures(texels),
        reference=np.asarray(reference, np.float64).reshape(-1, 4),
    )


@dataclass
class ClusteringMeasured:
    setup: ClusteringSetup
    compiled: geometry.CompiledScene
    environment: geometry.CompiledScene
    camera: geometry.Images
    receivers: list[ReceiverResult]
    offsets: dict[str, dict[str, list[float]]]  # point → knob → error per offset
    box: dict[str, Any] | None  # None: --no-studies left the studies out
    effect: str = "clustering"
    figures: list[Figure] = field(default_factory=list)
    files: list[tuple[str, bytes]] = field(default_factory=list)
    agreements: list[TargetAgreement] = field(default_factory=list)  # further targets
    #: The receivers' frame references, computing on the run's background thread since
    #: the receivers were measured (None: computed when the frame asks for them).
    frame_references: Future[list[clustering.FrameReference]] | None = None
    frame_points: list[tuple[NDArray[np.int64], tuple[Any, ...]]] | None = None

    @property
    def failures(self) -> list[str]:
        return [
            f"{r.spec.shape}: no variant and cluster count meets {r.spec.budget.describe()} "
            f"(best {r.choice.best.knob}: {r.spec.metric} "
            f"{r.choice.best.metrics[r.spec.metric]:.3g})"
            for r in self.receivers
            if r.choice.chosen is None
        ]

    def _emitted(self, r: ReceiverResult) -> EmittedReceiver:
        variant, side = parse_knob(r.emitted)
        m = r.measured[r.emitted]
        return EmittedReceiver(
            r.spec.shape,
            r.spec.point,
            tuple(float(v) for v in r.origin),  # type: ignore[arg-type]
            side,
            variant,
            r.spec.lobe,
            r.spec.fresnel,
            r.spec.albedo,
            r.cube_size,
            f"{r.spec.metric} {m[r.spec.metric]:.3g} (traced cube map, {len(r.x)} camera points)",
        )

    def shader(self, context: RunContext) -> ShaderPart:
        return clustering_part([self._emitted(r) for r in self.receivers], context.glsl)

    def frame_parts(self, glsl: str, context: RunContext) -> list[FramePart]:
        """Every receiver's pixels in the frame (:mod:`._frame`): its lobe integrated
        against the environment at every camera pixel (:func:`clustering.frame_reference`),
        the emitted ``clustering_<shape>`` with the GPU's cluster texture, and the engine
        default (classical clusters of the same count, a glossy lobe × Schlick)."""
        schlick: dict[str, NDArray[np.float64]] = {}
        defaults = []
        for r in self.receivers:
            item = self._emitted(r)
            fresnel = None
            if r.spec.lobe.glossy:
                fresnel = f"sf_default_fresnel_{item.identifier}"
                schlick[fresnel] = metal_f0(r.spec.metal, context.settings)
            defaults.append(replace(item, variant="classical", fresnel=fresnel))
        default_glsl = default_shader([clustering_part(defaults, context.glsl)], schlick, context)
        points = self.frame_points or _frame_points(self, context.settings)
        pixels = [pixel for pixel, _ in points]
        if self.frame_references is not None:
            context.progress(f"frame: the receivers' references at {sum(map(len, pixels))} pixels")
            references = self.frame_references.result()
        else:
            references = _frame_references(self, context.progress, points)
        parts = []
        for r, pixel, exact in zip(self.receivers, pixels, references, strict=True):
            spec = r.spec
            value = exact.value
            if not spec.lobe.glossy:  # a diffuse receiver's radiance: albedo/π × irradiance
                value = value * np.asarray(spec.albedo) / math.pi
            # The frame's reference against the effect's at the pixels they share.
            shared = value[np.searchsorted(pixel, r.pixel)]
            truth = (
                r.reference if spec.lobe.glossy else r.reference * np.asarray(spec.albedo) / math.pi
            )
            agreement = float(
                np.mean(np.abs(shared - truth)) / max(float(np.mean(np.abs(truth))), 1e-30)
            )
            if not agreement <= FRAME_AGREEMENT:
                raise RuntimeError(
                    f"{spec.shape}: the frame's reference differs from the effect's by "
                    f"{agreement:.3g} (relative mean) at the {len(r.pixel)} pixels they share, "
                    f"more than {FRAME_AGREEMENT}: one of them has not converged"
                )
            name = f"clustering_{glsl_identifier(spec.shape)}"
            textures = {"sf_clusters": r.gpu["texture"]}
            call = f"vec4({name}(sf_clusters, a, b, c), 1.0)"
            parts.append(
                FramePart(
                    self.effect,
                    spec.shape,
                    pixel,
                    value,
                    Shading(glsl, call, textures=textures),
                    Shading(default_glsl, call, textures=textures),
                    notes={
                        **exact.notes,
                        "against_effect": {
                            "pixels": len(r.pixel),
                            "relative_mean_difference": agreement,
                            "tolerance": FRAME_AGREEMENT,
                        },
                    },
                )
            )
        return parts

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        context.progress("clustering: reducing the GPU's cube maps and shading on the GPU")
        rows: list[CheckRow] = []
        faces: dict[str, clustering.CubeTexels] = {}
        reduced: dict[tuple[str, int], tuple[clustering.Clusters, NDArray[np.float32], float]] = {}
        reduced_in_targets: dict[tuple[str, int], list[TargetAgreement]] = {}
        for r in self.receivers:
            spec = r.spec
            point = self.setup.scene.point(spec.point)
            if spec.point not in faces:
                views = geometry.ViewSet(
                    f"cube:{spec.point}",
                    tuple(geometry.cube_views(point.position, point.cube_size)),
                    self.environment,
                )
                faces[spec.point] = clustering.cube_texels(geometry.gpu_set(views), point.position)
            texels = faces[spec.point]
            variant, side = parse_knob(r.emitted)
            if (spec.point, side) not in reduced:
                on_gpu, image = clustering.run_reduction(texels, side)
                in_jax = clustering.reduce(texels, side)
                difference = max(
                    float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
                    / max(float(np.max(np.abs(np.asarray(b)))), 1e-30)
                    for a, b in zip(on_gpu[:5], in_jax[:5], strict=True)
                )
                reduced[spec.point, side] = (on_gpu, image, difference)
            gpu_clusters, texture, reduction = reduced[spec.point, side]
            if self.setup.targets and (spec.point, side) not in reduced_in_targets:
                context.progress(f"clustering: the reduction in {', '.join(self.setup.targets)}")
                reduction_agreements = _reduction_in_targets(
                    texels, side, texture, context.target_files, self.setup.targets, spec.point
                )
                reduced_in_targets[spec.point, side] = reduction_agreements
                self.agreements += reduction_agreements
                rows += target_rows(self.effect, reduction_agreements)
            name = f"clustering_{glsl_identifier(spec.shape)}"
            eye_to_x = -r.view
            lobe_gpu = clustering.run_shading(
                glsl,
                f"vec4({name}_lobe(sf_clusters, a, b, c), 1.0)",
                texture,
                [r.x, r.normal, eye_to_x],
                f"{name}_lobe",
            )[:, :3].astype(np.float64)
            full_gpu = clustering.run_shading(
                glsl,
                f"vec4({name}(sf_clusters, a, b, c), 1.0)",
                texture,
                [r.x, r.normal, eye_to_x],
                name,
            )[:, :3].astype(np.float64)
            mirror_value = clustering.shade(variant, spec.lobe, gpu_clusters, r.x, r.normal, r.view)
            mirror = float(np.max(np.abs(lobe_gpu - mirror_value))) / max(
                float(np.max(np.abs(mirror_value))), 1e-30
            )
            finite = bool(np.all(np.isfinite(lobe_gpu)) and np.all(np.isfinite(full_gpu)))
            if spec.lobe.glossy:
                measured = errors(full_gpu, r.reference, True)
                radiance = full_gpu
            else:
                measured = errors(lobe_gpu, r.reference, False)
                radiance = full_gpu
            r.gpu = {
                "function": name,
                "texture": texture,
                "metrics": measured,
                "reduction_difference": reduction,
                "mirror_difference": mirror,
                "value": lobe_gpu if not spec.lobe.glossy else full_gpu,
                "radiance": radiance,
            }
            for check, value, limit in (
                ("finite", 0.0 if finite else math.inf, 0.0),
                ("reduction", reduction, REDUCTION_LIMIT),
                ("mirror", mirror, MIRROR_LIMIT),
                (spec.metric, measured[spec.metric], spec.budget[spec.metric]),
            ):
                rows.append(CheckRow(self.effect, spec.shape, r.emitted, name, check, value, limit))
            if self.setup.targets:
                context.progress(f"clustering: {name} in {', '.join(self.setup.targets)}")
                inputs = [r.x, r.normal, eye_to_x]
                mine: list[TargetAgreement] = []
                shading: list[tuple[str, NDArray[np.float64], NDArray[np.float64] | None]] = [
                    (f"{name}_lobe", lobe_gpu, np.asarray(mirror_value)),
                    (name, full_gpu, None),
                ]
                for function, gpu_value, reference in shading:
                    mine += check_sample_function(
                        context.target_files,
                        self.setup.targets,
                        function,
                        _shading_call(function),
                        inputs,
                        gpu_value,
                        item=spec.shape,
                        candidate=r.emitted,
                        textures={"sf_clusters": texture},
                        reference=reference,
                    )
                self.agreements += mine
                rows += target_rows(self.effect, mine)
        return rows

    # -- outputs -----------------------------------------------------------------------
    def _npz(self, r: ReceiverResult) -> bytes:
        arrays: dict[str, NDArray[Any]] = {
            "origin": r.origin,
            "x": r.x,
            "normal": r.normal,
            "view": r.view,
            "pixel": r.pixel,
            "reference": r.reference,
            "texel_sum": r.texel_sum,
        }
        for k, value in r.estimates.items():
            arrays[f"estimate_{k.replace(':', '_')}"] = value
        if r.gpu:
            arrays["estimate_gpu"] = r.gpu["value"]
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]
        return buffer.getvalue()

    def _radiance(self, r: ReceiverResult, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """What the camera shows: the glossy radiance, or albedo/π × irradiance."""
        if r.spec.lobe.glossy:
            return value
        assert r.spec.albedo is not None
        return value * np.asarray(r.spec.albedo) / math.pi

    def _images(self, r: ReceiverResult) -> bytes:
        shape = self.camera.shape.shape
        flat = np.zeros(self.camera.shape.size, bool)
        flat[r.pixel] = True
        rows, cols = crop_box(flat.reshape(shape), 6 * r.stride)
        rows = slice(rows.start, rows.stop, r.stride)
        cols = slice(cols.start, cols.stop, r.stride)

        def picture(value: NDArray[np.float64]) -> NDArray[np.float64]:
            image = self.camera.radiance.reshape(-1, 3).copy()
            image[r.pixel] = self._radiance(r, value)
            return image.reshape(self.camera.radiance.shape)[rows, cols]

        _, side = parse_knob(r.emitted)
        panels = [picture(r.reference)]
        panels += [
            picture(r.estimates[knob(v, side)])
            for v in clustering.VARIANTS
            if knob(v, side) in r.estimates
        ]
        chosen = r.gpu["value"] if r.gpu else r.estimates[r.emitted]
        panels.append(picture(chosen))
        error = np.zeros(self.camera.shape.size)
        if r.spec.lobe.glossy:
            error[r.pixel] = np.max(np.abs(chosen - r.reference), axis=1)
        else:
            size = np.maximum(np.linalg.norm(r.reference, axis=1), 1e-30)
            error[r.pixel] = np.linalg.norm(chosen - r.reference, axis=1) / size
        limit = max(r.spec.budget[r.spec.metric], 1e-6) * (2.0 if r.spec.lobe.glossy else 5.0)
        heat = error.reshape(shape)[rows, cols]
        scale = max(1, -(-PANEL_HEIGHT // heat.shape[0]))  # nearest, whole texels

        def up(a: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.repeat(np.repeat(a, scale, axis=0), scale, axis=1)

        return panels_png([up(p) for p in panels], up(heat), limit)

    def _figures(self, context: RunContext) -> list[Figure]:
        pending: list[tuple[str, Any, str, str]] = []
        for r in self.receivers:
            shape, metric = r.spec.shape, r.spec.metric
            key = glsl_identifier(shape)
            budget = r.spec.budget[metric]
            label = (
                "mean relative irradiance error"
                if metric == "irradiance_error"
                else "glossy radiance RMSE"
            )
            sides = sorted({parse_knob(k)[1] for k in r.measured})
            series = {
                v: [r.measured[knob(v, s)][metric] for s in sides]
                for v in clustering.VARIANTS
                if all(knob(v, s) in r.measured for s in sides)
            }
            points = [(k, float(reads(k)), m[metric]) for k, m in r.measured.items()]
            _, side = parse_knob(r.emitted)
            pending += [
                (
                    f"clustering_{key}_images.png",
                    partial(self._images, r),
                    f"{shape} ({r.spec.lobe.name}): the per-texel reference, the classical, "
                    f"point, disc and oriented variants at {side}×{side} clusters a face, and "
                    f"the chosen {r.emitted} as the GPU ran it, then its error (white: "
                    + (f"{2 * budget:g}" if r.spec.lobe.glossy else f"{5 * budget:.0%} relative")
                    + " or more).",
                    f"Clustered shading of {shape}: reference, four variants, chosen, error",
                ),
                (
                    f"clustering_{key}_sides.png",
                    context.plot(
                        knob_study_png,
                        f"{shape}: error against clusters a face side",
                        "clusters a face side (M)",
                        label,
                        sides,
                        series,
                        VARIANT_COLOURS,
                        1e-5,
                        budget,
                        True,
                    ),
                    f"{shape}: {label} of each variant against M (6M² clusters); dashed: "
                    "the budget.",
                    f"Error against cluster count for {shape}",
                ),
                (
                    f"clustering_{key}_pareto.png",
                    context.plot(
                        knob_pareto_png,
                        shape,
                        points,
                        r.emitted,
                        budget,
                        "cluster-texture reads per pixel (cost)",
                        label,
                        VARIANT_COLOURS,
                        1e-5,
                        True,
                    ),
                    f"{shape}: every candidate's cost and {label}; the choice ringed.",
                    f"Cost against error for {shape}",
                ),
            ]
        for point, study in self.offsets.items():
            emitted = {parse_knob(r.emitted)[1] for r in self.receivers if r.spec.point == point}
            side = max(emitted)
            series = {k: v for k, v in study.items() if k == "sh9" or parse_knob(k)[1] == side}
            pending.append(
                (
                    f"clustering_offset_{glsl_identifier(point)}.png",
                    context.plot(
                        knob_study_png,
                        f"point {point}: random points and normals at offset s",
                        "offset s (of the distance to the nearest wall)",
                        "mean relative irradiance error",
                        list(STUDY_OFFSETS),
                        series,
                        VARIANT_COLOURS,
                        1e-5,
                    ),
                    f"Offset from point {point}: mean relative irradiance error of each "
                    f"variant at {side}×{side} clusters a face, and the nine-coefficient "
                    "spherical-harmonics baseline, against the per-texel reference.",
                    f"Irradiance error against offset from {point}",
                )
            )
        if self.box is None:
            return [Figure(name, wait(), caption, alt) for name, wait, caption, alt in pending]
        box = self.box["irradiance_error"]
        pending.append(
            (
                "clustering_box.png",
                context.plot(
                    knob_study_png,
                    "the prototype's box: six constant walls, Lambert's closed form",
                    "offset s (|x|, the box [-1, 1]^3)",
                    "mean relative irradiance error",
                    list(STUDY_OFFSETS),
                    {
                        k: v
                        for k, v in box.items()
                        if k == "sh9" or parse_knob(k)[1] == max(BOX_SIDES)
                    },
                    VARIANT_COLOURS,
                    1e-5,
                ),
                f"The prototype's measurement against the exact polygon irradiance: each "
                f"variant at {max(BOX_SIDES)}×{max(BOX_SIDES)} clusters a face.",
                "Irradiance error against offset in the constant-wall box",
            )
        )
        return [Figure(name, wait(), caption, alt) for name, wait, caption, alt in pending]

    def summary_rows(self) -> list[str]:
        lines = [
            "",
            "| receiver | lobe | point | budget | chosen | reads | error (traced map) "
            "| of it: map, clustering | error (GPU) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in self.receivers:
            metric = r.spec.metric
            gpu = r.gpu.get("metrics", {}).get(metric, float("nan"))
            parts = r.parts
            lines.append(
                f"| {r.spec.shape} | {r.spec.lobe.name} | {r.spec.point} | {metric} "
                f"{r.spec.budget[metric]:g} | {r.emitted}"
                f"{'' if r.choice.chosen else ' (none meets)'} | {reads(r.emitted)} "
                f"| {parts['total']:.3g} | {parts['map']:.3g}, {parts['clustering']:.3g} "
                f"| {gpu:.3g} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        out = []
        for r in self.receivers:
            metric = r.spec.metric
            gpu = r.gpu.get("metrics", {}).get(metric, float("nan"))
            out.append(
                ChoiceRow(
                    self.effect,
                    f"{r.spec.shape} ({r.spec.lobe.name})",
                    f"{metric} {r.spec.budget[metric]:g}",
                    r.emitted,
                    r.choice.chosen is not None,
                    f"{reads(r.emitted)} texel reads",
                    f"{metric} {gpu:.3g} (GPU)",
                )
            )
        return out

    def results(self) -> dict[str, Any]:
        receivers = {}
        for r in self.receivers:
            receivers[r.spec.shape] = {
                "point": r.spec.point,
                "lobe": r.spec.lobe.name,
                "material": r.spec.material or None,
                "albedo": list(r.spec.albedo) if r.spec.albedo else None,
                "cube_size": r.cube_size,
                "points": len(r.x),
                "budget": r.spec.budget.as_dict(),
                "chosen": r.choice.chosen.knob if r.choice.chosen else None,
                "emitted": r.emitted,
                "candidates": {k: {"reads": reads(k), **m} for k, m in r.measured.items()},
                "reference": {
                    "method": "the per-texel sum with every edge texel refined into "
                    "factor x factor sub-texels",
                    "factor": r.refinement.factor,
                    "convergence": r.refinement.convergence,
                    "steps": [
                        {"factor": f, "change_from_previous": c} for f, c in r.refinement.steps
                    ],
                    "tolerance": r.spec.budget[r.spec.metric] * REFERENCE_SHARE,
                    "settled": r.refinement.convergence
                    <= r.spec.budget[r.spec.metric] * REFERENCE_SHARE,
                },
                "error_parts": r.parts,
                "candidates_against_texel_sum": {
                    k: errors(v, r.texel_sum, r.spec.lobe.glossy) for k, v in r.estimates.items()
                },
                "baseline": {
                    "name": "sh9"
                    if not r.spec.lobe.glossy
                    else f"classical:{parse_knob(r.emitted)[1]}",
                    **r.baseline,
                },
                "lobe_study_glossy_rmse": r.lobes,
                "visibility": r.visibility,
                "gpu": {
                    k: v
                    for k, v in r.gpu.items()
                    if k in ("function", "metrics", "reduction_difference", "mirror_difference")
                },
                "samples_file": f"clustering_{glsl_identifier(r.spec.shape)}.npz",
            }
        return {
            "variants": list(clustering.VARIANTS),
            "reads_per_cluster": VARIANT_READS,
            "receivers": receivers,
            "offset_study": {
                "offsets": list(STUDY_OFFSETS),
                "irradiance_error": self.offsets,
            },
            "box_study": self.box,
            "targets": target_results(self.agreements, self.setup.targets),
        }

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        self.figures = self._figures(context)
        self.files = [
            (f"clustering_{glsl_identifier(r.spec.shape)}.npz", self._npz(r))
            for r in self.receivers
        ]
        head = ["receiver", "knob", "reads", "error", "max", "against the per-texel sum", "", ""]
        table = []
        for r in self.receivers:
            metric = r.spec.metric
            worst = "glossy_max" if r.spec.lobe.glossy else "irradiance_max"
            for k, m in r.measured.items():
                candidate = next(c for c in r.choice.candidates if c.knob == k)
                mark = (
                    "chosen" if k == r.emitted else ("meets" if r.choice.meets(candidate) else "")
                )
                own = errors(r.estimates[k], r.texel_sum, r.spec.lobe.glossy)[metric]
                table.append(
                    [
                        r.spec.shape,
                        k,
                        reads(k),
                        f"{m[metric]:.3g}",
                        f"{m[worst]:.3g}",
                        f"{own:.3g}",
                        mark,
                        "",
                    ]
                )
            if r.gpu:
                g = r.gpu["metrics"]
                table.append(
                    [
                        r.spec.shape,
                        f"{r.emitted} on the GPU",
                        reads(r.emitted),
                        f"{g[metric]:.3g}",
                        f"{g[worst]:.3g}",
                        "",
                        f"reduction {r.gpu['reduction_difference']:.1e}",
                        f"mirror {r.gpu['mirror_difference']:.1e}",
                    ]
                )
        paragraphs = [
            "Each receiver's camera pixels (on a regular stride) are shaded from the clusters of "
            "the cube map traced at its reference point (the scene without the metals and the "
            "receivers). The reference is what that map stores, integrated without the map's own "
            "discretisation: every texel with its exact solid angle from the shaded point (Van "
            "Oosterom–Strackee per texel quad), the texels that straddle an edge (another shape, "
            "facet or pattern piece at a corner) refined into sub-texels, each traced, until the "
            "last refinement moves it by at most a tenth of the budget; like the method it "
            "ignores visibility from the shaded point. Each error splits into the map's own "
            "discretisation (the per-texel sum against the reference: a finer map fixes it) and "
            "the clustering's (the estimate against the per-texel sum: more clusters or another "
            "variant fix it; the table's column). Diffuse receivers are measured "
            "by the mean relative irradiance error, glossy ones by the RMSE of the reflected "
            "radiance (the exact spectral Fresnel in both). Cost: cluster-texture reads per "
            "pixel. The GPU row is the emitted function run on the GPU's reduction of a "
            "GPU-rendered cube map; reduction: its largest difference from the JAX reduction of "
            "the same texels, mirror: the emitted sum against the JAX sum on the same clusters "
            "(both relative to the largest value).",
        ]
        if self.box is None:
            paragraphs.append(f"Left out (--no-studies): {STUDIES_LEFT_OUT['clustering']}.")
        else:
            box = self.box["irradiance_error"]
            paragraphs.append(
                "The prototype's box ([−1, 1]³, six constant walls, against Lambert's closed "
                f"form; {BOX_POINTS} random points and normals at each offset): at s = "
                + ", ".join(
                    f"{s:g}: classical {box['classical:8'][i]:.1%}, point "
                    f"{box['point:8'][i]:.1%}, disc {box['disc:8'][i]:.1%}, oriented "
                    f"{box['oriented:8'][i]:.2%}"
                    for i, s in enumerate(STUDY_OFFSETS)
                    if s > 0
                )
                + " (8×8 clusters a face)."
            )
        for r in self.receivers:
            metric = r.spec.metric
            extra = ""
            if r.visibility:
                extra = (
                    " Against the irradiance traced with visibility at "
                    f"{int(r.visibility['points'])} of its points ({VISIBILITY_SIZE}² faces): "
                    "the reference (visibility ignored) is off by "
                    f"{r.visibility['reference_error']:.1%}, the choice by "
                    f"{r.visibility['chosen_error']:.1%} (what the method cannot see)."
                    f" The spherical-harmonics baseline: {r.baseline['irradiance_error']:.1%}."
                )
            elif r.lobes:
                extra = (
                    " Glossy RMSE of the chosen variant (classical) per lobe setting: "
                    + ", ".join(
                        f"{name} {v['chosen']:.3g} ({v['classical']:.3g})"
                        for name, v in r.lobes.items()
                    )
                    + "."
                )
            gpu = f" On the GPU: {metric} {r.gpu['metrics'][metric]:.3g}." if r.gpu else ""
            parts, refined = r.parts, r.refinement
            steps = ", ".join(f"×{f}: {c:.2g}" for f, c in refined.steps)
            tolerance = r.spec.budget[metric] * REFERENCE_SHARE
            if refined.convergence > tolerance:
                steps += (
                    f" (not within a tenth of the budget, {tolerance:.2g}, at the finest "
                    "refinement: the reference is uncertain by about its last step)"
                )
            paragraphs.append(
                f"{r.spec.shape} ({r.spec.lobe.name}, point {r.spec.point}, {len(r.x)} points): "
                f"chosen {r.emitted}, {metric} {parts['total']:.3g}, of which the {r.cube_size}² "
                f"map's own discretisation {parts['map']:.3g} and the clustering's "
                f"{parts['clustering']:.3g} (the two need not add). Reference refined ×"
                f"{refined.factor} at the edge texels; each refinement moved it by ({metric}) "
                f"{steps}.{extra}{gpu}"
            )
        results = self.results()
        if self.setup.targets:
            paragraphs.append(
                target_paragraph(results["targets"], "reduction and shading functions")
            )
        return table_section(
            "Glossy and diffuse reflections: clustered cube maps against the "
            "integral of the map's environment (thesis III)",
            paragraphs,
            head,
            table,
            self.figures,
            results,
            self.files,
            folds=[
                (r.spec.shape, f"clustering_{glsl_identifier(r.spec.shape)}_")
                for r in self.receivers
            ],
        )


def _frame_points(
    measured: ClusteringMeasured, settings: ColourSettings
) -> list[tuple[NDArray[np.int64], tuple[Any, ...]]]:
    """Each receiver's frame pixels (every camera pixel of its shape) and the arguments
    of its :func:`clustering.frame_reference` there."""
    assert measured.setup.scene.camera is not None  # the receivers' points are its pixels
    eye = geometry.camera_view(measured.setup.scene.camera).eye
    out = []
    for r in measured.receivers:
        spec = r.spec
        shape = measured.compiled.shape_names.index(spec.shape)
        pixel, _, x, normal, view = _camera_points(measured.camera, eye, shape, None)
        table = _fresnel_table(spec.metal, settings) if spec.lobe.glossy else None
        point = measured.setup.scene.point(spec.point)
        arguments = (point.position, point.cube_size, spec.lobe, x, normal, view, table)
        out.append((pixel, arguments))
    return out


def _frame_references(
    measured: ClusteringMeasured,
    progress: Any,
    points: list[tuple[NDArray[np.int64], tuple[Any, ...]]],
) -> list[clustering.FrameReference]:
    """Every receiver's :func:`clustering.frame_reference` at its frame pixels
    (:func:`_frame_points`)."""
    out = []
    for r, (pixel, arguments) in zip(measured.receivers, points, strict=True):
        if progress is not None:
            progress(f"frame: {r.spec.shape}'s reference at {len(pixel)} pixels")
        out.append(clustering.frame_reference(measured.environment, *arguments))
    return out


def _start_frame_references(measured: ClusteringMeasured, context: RunContext) -> None:
    """Start the receivers' frame references on the run's background thread (where it
    has one): they take the longest of the frame (half a minute on the default scene)
    and need only the traced camera and maps, so they overlap the GPU checks, which
    keep the command's thread on the GL device, g++ and the figure workers (issue 27).
    Their inputs are gathered here, on the command's thread."""
    if context.background is None:
        return
    measured.frame_points = _frame_points(measured, context.settings)
    measured.frame_references = context.background.submit(
        partial(_frame_references, measured, None, measured.frame_points)
    )


def measure_clustering(setup: ClusteringSetup, context: RunContext) -> ClusteringMeasured:
    """Trace the camera and each reference point's cube map, then measure every
    receiver's candidates and the studies."""
    context.progress(f"clustering: tracing the camera for {len(setup.receivers)} receivers")
    compiled = setup.scene.compile()
    names = compiled.shape_names
    dropped = compiled.reflector.copy()
    for r in setup.receivers:
        dropped[names.index(r.shape)] = True
    environment = compiled.without(dropped)
    camera = geometry.view_set(setup.scene, compiled, "camera")
    image = geometry.traced_set(camera)[0]
    eye = camera.views[0].eye
    texels: dict[str, clustering.CubeTexels] = {}
    clusters: dict[str, dict[int, clustering.Clusters]] = {}
    sides = sorted({parse_knob(k)[1] for k in setup.knobs})
    results = []
    for spec in setup.receivers:
        if spec.point not in texels:
            point = setup.scene.point(spec.point)
            context.progress(f"clustering: tracing the cube map at {spec.point}")
            texels[spec.point] = _texels(environment, point.position, point.cube_size)
            clusters[spec.point] = {s: clustering.reduce(texels[spec.point], s) for s in sides}
        results.append(
            _measure_receiver(
                spec,
                texels[spec.point],
                clusters[spec.point],
                environment,
                (image, eye),
                names.index(spec.shape),
                setup.knobs,
                context.settings,
                context.progress,
                context.studies,
            )
        )
    measured = ClusteringMeasured(setup, compiled, environment, image, results, {}, None)
    _start_frame_references(measured, context)
    if not context.studies:
        return measured
    room = (
        np.asarray(setup.scene.room_min, np.float64),
        np.asarray(setup.scene.room_max, np.float64),
    )
    context.progress("clustering: the offset and box studies")
    offsets = {
        point: _offset_study(t, clusters[point], environment, room, setup.knobs)
        for point, t in texels.items()
    }
    measured.offsets, measured.box = offsets, box_study()
    return measured
