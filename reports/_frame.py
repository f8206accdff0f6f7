"""The frame (issue 28): a scene's camera view drawn three ways and measured.

1. **reference** (float64): the traced camera image (:func:`geometry.traced_set`: each
   pixel's first hit, emitters by their closed-form pattern, any other surface as the
   geometry's checks shade it), with every reflector's and receiver's pixels replaced by
   its effect's exact value there (:class:`FramePart.reference`): a mirror's traced
   reflection times the exact spectral Fresnel, a receiver's lobe integrated against the
   environment without the cube map's texels; then a glass's pixels (a glass is drawn
   over the scene: :attr:`FramePart.overlay`), its exact trace through the glass;
2. **emitted** (the GPU, float32): the camera rasterised once (the G-buffer of
   :func:`geometry.gpu_set`), then every reflector's and receiver's pixels shaded by its
   function of the run's shader file with the run's GPU textures (a deferred pass of the
   file the run writes; nothing re-implemented), a glass's at its analytic entry points;
3. **engine default** (the GPU): the same pass with what an engine draws without
   shadefit: classical (infinitely distant) cube-map lookups times Schlick with the
   metal's exact F0, classical clusters for receivers, classical refraction for glasses
   (:data:`DEFAULT_DESCRIPTION`).

Measured: NVIDIA's FLIP (Andersson et al. 2020, "FLIP: A Difference Evaluator for
Alternating Images", HPG; the ``flip-evaluator`` package, its reference implementation)
of each against the reference, in LDR after the tone map :func:`tone_map` (exposure
:data:`EXPOSURE`, clipped to [0, 1], the sRGB transfer function: the PNGs' encoding),
at :data:`FLIP_PPD` pixels per degree, as the mean over the frame, over each effect's
shapes and per shape (masks from the reference's id buffer); and the RMSE of the linear
radiance and the largest CIEDE2000 there. HDR-FLIP is added where the reference's
radiance exceeds 1 (:data:`HDR_ABOVE`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit import geometry, glrun
from shadefit.data.memo import memoised
from shadefit.fits import Budget, ShaderPart, assemble_shader, glsl_float, glsl_identifier
from shadefit.fresnel import ColourSettings, delta_e_2000, load_metal, rgb_reflectance

from ._effect import CheckRow, ChoiceRow, Figure, Measured, RunContext, Section
from ._images import _encode_srgb, _png, exr_bytes, side_by_side

__all__ = [
    "DEFAULT_DESCRIPTION",
    "EXPOSURE",
    "FLIP_PPD",
    "FrameImages",
    "FrameMeasured",
    "FramePart",
    "FrameSource",
    "Shading",
    "WholeFrameSource",
    "default_shader",
    "flip",
    "measure_frame",
    "metal_f0",
    "tone_map",
]

F64 = NDArray[np.float64]
#: The tone map's exposure: linear radiance is multiplied by it before clipping.
EXPOSURE = 1.0
#: FLIP's observer: pixels per degree of visual angle (its default: a 0.7 m wide 4K
#: monitor seen from 0.7 m).
FLIP_PPD = 67.0
#: HDR-FLIP is reported too where the reference's largest radiance exceeds this.
HDR_ABOVE = 1.0
#: The first screen's figure shows each image at least this many pixels high (a smaller
#: frame is enlarged by whole pixels).
PANEL_HEIGHT = 200
#: What the engine-default image draws, as results.json and the report name it.
DEFAULT_DESCRIPTION = (
    "classical (infinitely distant) cube-map lookup of the same GPU cube map times "
    "Schlick's approximation with the metal's exact F0 for mirrors; classical clusters "
    "(the cube map seen from infinitely far) of the same count for receivers, a glossy "
    "one times Schlick with its metal's F0; classical refraction (one refraction at the "
    "entry, the same map read as if infinitely far) weighed by Schlick with F0 from n "
    "for glasses"
)
#: The images, in the order the report and results.json list them.
IMAGES = ("reference", "emitted", "default")


@dataclass(frozen=True)
class Shading:
    """One way of drawing a shape's pixels on the GPU: ``call``, a ``vec4`` expression
    of ``a`` (world position), ``b`` (normal) and ``c`` (view direction, eye to
    position, unit), after the shader file ``glsl``, with its samplers bound."""

    glsl: str
    call: str
    textures: Mapping[str, NDArray[np.float32]] = field(default_factory=dict)
    cubes: Mapping[str, NDArray[np.float32]] = field(default_factory=dict)

    def run(self, inputs: Sequence[F64], name: str) -> F64:
        if not len(inputs[0]):
            return np.zeros((0, 3))
        value = glrun.render_samples(
            self.glsl,
            self.call,
            inputs,
            textures=dict(self.textures) or None,
            cubes=dict(self.cubes) or None,
            name=name,
        )
        return np.asarray(value[:, :3], np.float64)


@dataclass(frozen=True)
class FramePart:
    """One shape an effect draws in the frame: its exact radiance at its pixels of the
    traced camera image (flat indices), how the emitted file and the engine default draw
    it, and, for a mirror, the reference with one factor swapped for the emitted one
    (``split``: ``lookup`` = the emitted lookup's radiance × the exact Fresnel,
    ``fresnel`` = the exact hit's radiance × the emitted Fresnel), which says how much
    of its error each factor makes."""

    effect: str
    shape: str
    pixels: NDArray[np.int64]
    reference: F64
    emitted: Shading
    default: Shading
    split: Mapping[str, F64] = field(default_factory=dict)
    #: How the reference was computed (its algorithm, size, cost), for results.json.
    notes: Mapping[str, Any] = field(default_factory=dict)
    #: A shape drawn over the scene rather than one of the room's (a glass): the G-buffer
    #: of its own pixels (world position, normal, view: its analytic surface), which the
    #: emitted and default shadings read instead of the rasterised one's.
    overlay: tuple[F64, F64, F64] | None = None


@dataclass(frozen=True)
class FrameImages:
    """A frame an effect makes whole (thesis IV's camera image: the radiance its VPLs
    reflect at every pixel of the camera's G-buffer): the three images ``(h, w, 3)``,
    row 0 at the bottom, the masks of its regions (``effect:<name>``, ``shape:<name>``),
    the tone map's exposure and how each image was made."""

    images: Mapping[str, F64]
    regions: Mapping[str, NDArray[np.bool_]]
    exposure: float
    made: Mapping[str, str]


@runtime_checkable
class WholeFrameSource(Protocol):
    """An effect that draws the whole frame itself."""

    def frame_images(self, glsl: str, context: RunContext) -> FrameImages:
        """Its three images (after its GPU checks)."""
        ...


@runtime_checkable
class FrameSource(Protocol):
    """An effect that draws shapes in the frame."""

    def frame_parts(self, glsl: str, context: RunContext) -> list[FramePart]:
        """Its shapes (after its GPU checks, whose GPU textures it reuses)."""
        ...


def metal_f0(metal: str, settings: ColourSettings) -> F64:
    """``(3,)``: the exact normal-incidence RGB reflectance of ``metal``, the F0 an
    engine's Schlick default takes (:func:`default_shader`)."""
    return np.asarray(rgb_reflectance(load_metal(metal).constants, np.ones(1), settings))[0]


def default_shader(
    parts: Sequence[ShaderPart], schlick: Mapping[str, ArrayLike], context: RunContext
) -> str:
    """The engine default's shader file: ``parts`` (an effect's functions emitted with
    the classical knob) after ``vec3 <name>(float cos_theta)``, Schlick's approximation
    with the F0 of ``schlick[name]`` (clipped to [0, 1], as an engine's F0 colour is),
    for every name the parts call as their Fresnel."""
    body = []
    for name, f0 in schlick.items():
        if glsl_identifier(name) != name:
            raise ValueError(f"not a GLSL function name: {name!r}")
        rgb = ", ".join(glsl_float(float(v)) for v in np.clip(np.asarray(f0, float), 0.0, 1.0))
        body += [
            f"vec3 {name}(float cos_theta) {{",
            f"    vec3 f0 = vec3({rgb});",
            "    float m = 1.0 - clamp(cos_theta, 0.0, 1.0);",
            "    return f0 + (vec3(1.0) - f0) * (m * m * m * m * m);",
            "}",
        ]
    fresnel = ShaderPart(
        "the engine default (Schlick with F0; not shadefit's output)",
        ("Schlick 1994: F0 + (1 - F0)(1 - cos)^5, F0 the exact normal-incidence RGB.",),
        "",
        "\n".join(body),
    )
    return assemble_shader(
        [fresnel, *parts],
        version=context.version,
        command=context.command,
        settings=context.settings,
        target=context.glsl,
    )


def tone_map(radiance: F64, exposure: float = EXPOSURE) -> F64:
    """Linear RGB to the display values FLIP's LDR mode reads: × ``exposure``, clipped
    to [0, 1], then the sRGB transfer function (IEC 61966-2-1)."""
    x = np.clip(np.nan_to_num(radiance * exposure, nan=0.0, posinf=1.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def flip(reference: F64, test: F64, hdr: bool = False, exposure: float = EXPOSURE) -> F64:
    """The FLIP error map ``(h, w)`` of ``test`` against ``reference`` (linear RGB,
    ``(h, w, 3)``, row 0 at the bottom): LDR of their tone maps at ``exposure``, or
    HDR-FLIP of the linear values (its own exposures, ACES tone curve); kept by
    :mod:`shadefit.data.memo` under the two images (six maps: 2 s of a warm run)."""
    a = np.asarray(reference, np.float64)
    b = np.asarray(test, np.float64)
    return memoised(
        "reports.flip",
        (a, b, bool(hdr), float(exposure), FLIP_PPD),
        lambda: _flip(a, b, hdr, exposure),
        code=("reports",),
    )


def _flip(reference: F64, test: F64, hdr: bool, exposure: float) -> F64:
    import flip_evaluator

    if hdr:
        a = np.maximum(np.nan_to_num(reference, nan=0.0, posinf=0.0), 0.0)
        b = np.maximum(np.nan_to_num(test, nan=0.0, posinf=0.0), 0.0)
        mode = "HDR"
    else:
        a, b, mode = tone_map(reference, exposure), tone_map(test, exposure), "LDR"
    error, _, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(a[::-1], np.float32),
        np.ascontiguousarray(b[::-1], np.float32),
        mode,
        inputsRGB=not hdr,
        applyMagma=False,
        computeMeanError=False,
        parameters={"ppd": FLIP_PPD},
    )
    return np.asarray(error, np.float64).reshape(reference.shape[:2])[::-1]


def _magma(values: F64) -> NDArray[np.uint8]:
    from matplotlib import colormaps

    rgba = colormaps["magma"](np.clip(values, 0.0, 1.0))
    return np.round(rgba[..., :3] * 255).astype(np.uint8)


def _stats(
    reference: F64, test: F64, error: F64, mask: NDArray[np.bool_], context: RunContext
) -> dict[str, float]:
    """FLIP mean, radiance RMSE and the largest CIEDE2000 over ``mask``."""
    if not mask.any():
        return {"pixels": 0.0}
    a, b = reference[mask], test[mask]
    de = np.asarray(delta_e_2000(np.clip(a, 0, None), np.clip(b, 0, None), context.settings))
    return {
        "pixels": float(mask.sum()),
        "flip_mean": float(np.mean(error[mask])),
        "rmse": float(np.sqrt(np.mean((a - b) ** 2))),
        "max_delta_e": float(np.max(de)),
    }


@dataclass
class FrameMeasured:
    """The frame of one run (an :class:`~._effect.Measured` of effect ``image``)."""

    shape_id: NDArray[np.int32]  # the reference's id buffer (−1: nothing)
    images: Mapping[str, F64]  # reference, emitted, default: (h, w, 3)
    regions: Mapping[str, NDArray[np.bool_]]  # effect:<name>, shape:<name>
    parts: list[FramePart]
    budget: Budget | None
    made: Mapping[str, str]  # how each image was made
    exposure: float = EXPOSURE
    effect: str = "image"
    maps: dict[str, F64] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)

    @property
    def failures(self) -> list[str]:
        return []

    def shader(self, context: RunContext) -> ShaderPart | None:
        return None

    def _measure(self, context: RunContext) -> None:
        reference = self.images["reference"]
        hdr = bool(np.nanmax(reference) * self.exposure > HDR_ABOVE)
        masks = {"frame": np.ones(self.shape_id.shape, bool), **self.regions}
        numbers: dict[str, Any] = {}
        for name in IMAGES[1:]:
            error = flip(reference, self.images[name], exposure=self.exposure)
            self.maps[name] = error
            regions = {
                k: _stats(reference, self.images[name], error, m, context) for k, m in masks.items()
            }
            entry: dict[str, Any] = {
                "flip_mean": regions["frame"]["flip_mean"],
                "rmse": regions["frame"]["rmse"],
                "max_delta_e": regions["frame"]["max_delta_e"],
                "effects": {
                    k.split(":", 1)[1]: v for k, v in regions.items() if k.startswith("effect:")
                },
                "shapes": {
                    k.split(":", 1)[1]: v for k, v in regions.items() if k.startswith("shape:")
                },
            }
            if hdr:
                hdr_error = flip(reference, self.images[name], hdr=True)
                entry["hdr_flip_mean"] = float(np.mean(hdr_error))
            numbers[name] = entry
        split: dict[str, dict[str, float]] = {}
        for part in self.parts:
            if not part.split:
                continue
            mask = masks[f"shape:{part.shape}"]
            split[part.shape] = {"emitted": numbers["emitted"]["shapes"][part.shape]["flip_mean"]}
            for factor, values in part.split.items():
                swapped = reference.reshape(-1, 3).copy()
                swapped[part.pixels] = values
                error = flip(reference, swapped.reshape(reference.shape), exposure=self.exposure)
                split[part.shape][f"{factor}_only"] = float(np.mean(error[mask]))
        self.numbers = {**numbers, "split": split, "hdr": hdr}

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        self._measure(context)
        if self.budget is None:
            return []
        return [
            CheckRow(
                self.effect,
                "camera",
                "emitted",
                "the frame",
                metric,
                float(self.numbers["emitted"][metric]),
                limit,
            )
            for metric, limit in self.budget.bounds.items()
        ]

    # -- outputs ---------------------------------------------------------------------
    def _files(self, context: RunContext) -> list[tuple[str, bytes]]:
        comments = {"software": f"shadefit {context.version}", "command": context.command}
        files: list[tuple[str, bytes]] = []
        for name in IMAGES:
            image = self.images[name]
            files.append(
                (
                    f"image_{name}.exr",
                    exr_bytes(
                        {
                            "R": image[..., 0],
                            "G": image[..., 1],
                            "B": image[..., 2],
                            "id": self.shape_id + 1,
                        },
                        {**comments, "image": name},
                    ),
                )
            )
            files.append((f"image_{name}.png", _png(_encode_srgb(image * self.exposure))))
        for name in IMAGES[1:]:
            files.append((f"image_flip_{name}.png", _png(_magma(self.maps[name]))))
        return files

    def panels(self) -> bytes:
        """The first screen's figure: reference, emitted and default on top, the two FLIP
        maps below (under the emitted and the default)."""
        scale = max(1, -(-PANEL_HEIGHT // self.shape_id.shape[0]))  # small frames enlarged

        def up(a: NDArray[np.uint8]) -> NDArray[np.uint8]:
            return np.repeat(np.repeat(a, scale, axis=0), scale, axis=1)

        top = side_by_side([up(_encode_srgb(self.images[n] * self.exposure)) for n in IMAGES])
        height, width = (scale * v for v in self.images["reference"].shape[:2])
        blank = np.full((height, width, 3), 255, np.uint8)
        bottom = side_by_side([blank, *(up(_magma(self.maps[n])) for n in IMAGES[1:])])
        gap = np.full((4, top.shape[1], 3), 255, np.uint8)
        return _png(np.concatenate([bottom, gap, top]))  # row 0 at the bottom

    def headline(self) -> str:
        e, d = self.numbers["emitted"], self.numbers["default"]
        return (
            f"FLIP {e['flip_mean']:.3f} for the emitted shaders against {d['flip_mean']:.3f} "
            "with the engine's default"
        )

    def results(self) -> dict[str, Any]:
        height, width = self.shape_id.shape
        return {
            "resolution": [width, height],
            "images": dict(self.made),
            "tone_map": {
                "exposure": self.exposure,
                "clip": [0.0, 1.0],
                "transfer": "sRGB (IEC 61966-2-1), applied to the working space's values",
            },
            "flip": {"implementation": _flip_version(), "mode": "LDR", "ppd": FLIP_PPD},
            "files": [name for name, _ in self._files_names()],
            **self.numbers,
            "parts": {
                p.shape: {"effect": p.effect, "pixels": len(p.pixels), **dict(p.notes)}
                for p in self.parts
            },
            **({"budget": dict(self.budget.bounds)} if self.budget else {}),
        }

    def _files_names(self) -> list[tuple[str, None]]:
        names = [f"image_{n}.{ext}" for n in IMAGES for ext in ("exr", "png")]
        return [(n, None) for n in [*names, *(f"image_flip_{n}.png" for n in IMAGES[1:])]]

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        e, d = self.numbers["emitted"], self.numbers["default"]
        table = [
            _row(
                "whole frame",
                int((e["effects"] and sum(v["pixels"] for v in e["shapes"].values())) or 0),
                e,
                d,
            )
        ]
        table[0][1] = str(self.shape_id.size)
        for effect, stats in e["effects"].items():
            table.append(
                _row(f"{effect} shapes", int(stats["pixels"]), stats, d["effects"][effect])
            )
        for shape, stats in e["shapes"].items():
            table.append(_row(shape, int(stats["pixels"]), stats, d["shapes"][shape]))
        split_rows = [
            [shape, f"{v['emitted']:.4f}", f"{v['lookup_only']:.4f}", f"{v['fresnel_only']:.4f}"]
            for shape, v in self.numbers["split"].items()
        ]
        figure = Figure(
            "image_frame.png",
            self.panels(),
            "The camera view: the exact reference, the emitted shaders on the GPU and the "
            "engine's default (top); the FLIP maps of the emitted and of the default against "
            f"the reference (bottom; magma, 0 to 1). {self.headline()}.",
            "Three renders of the scene side by side and two FLIP error maps",
        )
        values = {
            "headline": self.headline(),
            "made": dict(self.made),
            "panel": figure,
            "head": [
                "pixels of",
                "pixels",
                "FLIP emitted",
                "FLIP default",
                "RMSE emitted",
                "RMSE default",
                "max ΔE00 emitted",
                "max ΔE00 default",
            ],
            "rows": table,
            "split": split_rows,
            "ppd": FLIP_PPD,
            "exposure": f"{self.exposure:.4g}",
            "budget": "" if self.budget is None else self.budget.describe(),
            "checks": [r for r in rows],
        }
        return Section(
            "frame.html.j2", values, (figure,), self.results(), tuple(self._files(context))
        )

    def summary_rows(self) -> list[str]:
        e, d = self.numbers["emitted"], self.numbers["default"]
        lines = [
            f"The camera view, {self.headline()} (mean over the frame; 0 is identical).",
            "",
            "| pixels of | FLIP emitted | FLIP default |",
            "|---|---|---|",
        ]
        for effect, stats in e["effects"].items():
            other = d["effects"][effect]["flip_mean"]
            lines.append(f"| {effect} shapes | {stats['flip_mean']:.4f} | {other:.4f} |")
        for shape, stats in e["shapes"].items():
            lines.append(
                f"| {shape} | {stats['flip_mean']:.4f} | {d['shapes'][shape]['flip_mean']:.4f} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        return []


def _row(label: str, pixels: int, e: Mapping[str, float], d: Mapping[str, float]) -> list[str]:
    return [
        label,
        str(pixels),
        f"{e['flip_mean']:.4f}",
        f"{d['flip_mean']:.4f}",
        f"{e['rmse']:.4f}",
        f"{d['rmse']:.4f}",
        f"{e['max_delta_e']:.2f}",
        f"{d['max_delta_e']:.2f}",
    ]


def _flip_version() -> str:
    from importlib.metadata import version

    return f"flip-evaluator {version('flip-evaluator')}"


def _view_directions(position: F64, eye: F64) -> F64:
    view = position - eye
    length = np.linalg.norm(view, axis=-1, keepdims=True)
    return view / np.where(length > 0, length, 1.0)


#: How the reference and the emitted image of the reflect and clustering frame are made.
REFERENCE_DESCRIPTION = (
    "each pixel's first hit traced in float64: emitters by their closed-form pattern, a "
    "reflector's pixel its reflected ray traced through the environment (the scene without "
    "its reflectors) times the exact spectral Fresnel, a receiver's its lobe integrated "
    "against the environment its reference point sees, a glass's its rays traced through "
    "the glass (Snell, total internal reflection, exact Fresnel) and the room; any other "
    "surface as the geometry's checks shade it (a metal neither effect draws is black)"
)
EMITTED_DESCRIPTION = (
    "one raster pass of the camera (the G-buffer), then every reflector's and receiver's "
    "pixels shaded by its function of the run's shader file with the run's GPU cube maps "
    "and cluster textures; a glass's pixels (its analytic entry points: a glass is drawn "
    "over the scene) by its refract_<glass> with its own map and the GPU's room map"
)


def measure_frame(
    scene: geometry.SceneGeometry,
    measured: Sequence[Measured],
    glsl: str,
    budget: Budget | None,
    context: RunContext,
) -> FrameMeasured | None:
    """The frame of a run whose effects draw in it (None: the scene has no camera, or no
    effect draws in it). The reflect and clustering effects draw their shapes into the
    traced and the rasterised camera view; the VPL effect makes its frame whole."""
    if scene.camera is None or not glsl:
        return None
    sources = [m for m in measured if isinstance(m, FrameSource)]
    if not sources:
        whole = [m for m in measured if isinstance(m, WholeFrameSource)]
        if not whole:
            return None
        frame = whole[0].frame_images(glsl, context)
        height, width = frame.images["reference"].shape[:2]
        return FrameMeasured(
            np.zeros((height, width), np.int32),
            frame.images,
            frame.regions,
            [],
            budget,
            frame.made,
            frame.exposure,
        )
    context.progress("frame: each effect's shapes, their references and GPU passes")
    compiled = scene.compile()
    camera = geometry.view_set(scene, compiled, "camera")
    parts = [p for m in sources for p in m.frame_parts(glsl, context)]
    if not parts:
        return None
    context.progress(f"frame: drawing the camera view three ways ({len(parts)} shapes)")
    traced = geometry.traced_set(camera)[0]
    raster = geometry.gpu_set(camera)[0]
    eye = camera.views[0].eye
    height, width = traced.shape.shape
    reference = traced.radiance.reshape(-1, 3).copy()
    emitted = raster.radiance.reshape(-1, 3).copy()
    default = emitted.copy()
    shapes = list(compiled.shape_names)
    position = raster.position.reshape(-1, 3)
    normal = raster.normal.reshape(-1, 3)
    view = _view_directions(position, eye)
    seen = raster.shape.reshape(-1)
    # the room's shapes first, then what is drawn over them (glasses)
    parts.sort(key=lambda p: p.overlay is not None)
    for part in parts:
        reference[part.pixels] = part.reference
        if part.overlay is None:
            mine = np.flatnonzero(seen == shapes.index(part.shape))
            inputs = [position[mine], normal[mine], view[mine]]
        else:
            mine, inputs = part.pixels, list(part.overlay)
        emitted[mine] = part.emitted.run(inputs, f"frame_{part.shape}")
        default[mine] = part.default.run(inputs, f"frame_default_{part.shape}")
    images = {
        "reference": reference.reshape(height, width, 3),
        "emitted": emitted.reshape(height, width, 3),
        "default": default.reshape(height, width, 3),
    }
    bad = [n for n, i in images.items() if not np.all(np.isfinite(i))]
    if bad:
        raise ValueError(f"the frame's {', '.join(bad)} image holds values that are not finite")
    covered = np.zeros(traced.shape.shape, bool)  # drawn over by an overlay
    masks: dict[str, NDArray[np.bool_]] = {}
    for part in reversed(parts):  # overlays first: they hide what lies behind them
        if part.overlay is None:
            mask = (traced.shape == shapes.index(part.shape)) & ~covered
        else:
            mask = np.zeros(covered.size, bool)
            mask[part.pixels] = True
            mask = mask.reshape(covered.shape) & ~covered
            covered |= mask
        masks[part.shape] = mask
    regions: dict[str, NDArray[np.bool_]] = {}
    for part in parts:
        key = f"effect:{part.effect}"
        regions[key] = regions.get(key, np.zeros(covered.shape, bool)) | masks[part.shape]
    for part in parts:
        regions[f"shape:{part.shape}"] = masks[part.shape]
    made = {
        "reference": REFERENCE_DESCRIPTION,
        "emitted": EMITTED_DESCRIPTION,
        "default": DEFAULT_DESCRIPTION,
    }
    return FrameMeasured(traced.shape, images, regions, parts, budget, made)
