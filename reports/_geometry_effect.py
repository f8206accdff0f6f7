"""The scene's geometry in ``shadefit run`` (the geometry issue's GPU checks): every view
the scene defines (its camera; a cube map per reference point) traced exactly and
rasterised on the GPU, compared pixel by pixel (:func:`geometry.compare_images`), gated
like any effect's checks, and shown in the report.

It plugs into the effect interface (:mod:`._effect`) without a shader part of its own:
the radiance patterns are the test scene's, not something a user ships. A scene has it
when it has a ``[room]``; it is not listed in ``effects``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shadefit import geometry
from shadefit.fits import ShaderPart

from ._effect import CheckRow, ChoiceRow, Figure, RunContext, Section, table_section
from ._images import comparison_png, cube_cross

__all__ = ["GeometryMeasured", "GeometrySetup"]

#: What the checks call the GPU code they check.
_RASTERISER = "rasteriser"


def view_label(views: geometry.ViewSet) -> str:
    width, height = views.views[0].size
    return f"6 × {width}²" if views.cube else f"{width}×{height}"


def view_checks(summary: dict[str, Any]) -> list[tuple[str, float, float]]:
    """A view's checks: (name, measured, limit), from :func:`geometry.summarise`."""
    return [
        ("edge_fraction", float(summary["edge_fraction"]), geometry.EDGE_LIMIT),
        ("mismatch_fraction", float(summary["mismatch_fraction"]), geometry.MISMATCH_LIMIT),
        ("distance", float(summary["distance_error"]), geometry.DISTANCE_TOLERANCE),
        ("radiance", float(summary["radiance_error"]), geometry.RADIANCE_TOLERANCE),
        ("normal", float(summary["normal_error"]), geometry.NORMAL_TOLERANCE),
    ]


def compare_set(
    views: geometry.ViewSet, traced: list[geometry.Images], gpu: list[geometry.Images]
) -> list[geometry.Comparison]:
    corners = geometry.corner_hits(views.scene, views.views)
    return [
        geometry.compare_images(views.scene, v, t, g, c)
        for v, t, g, c in zip(views.views, traced, gpu, corners, strict=True)
    ]


def display(views: geometry.ViewSet, images: Sequence[np.ndarray]) -> np.ndarray:
    """A view's per-image arrays as one display array (a cube map as its cross)."""
    if views.cube:
        # cube_cross wants t = 0 at the top of each face; GL rows put it at the bottom.
        return cube_cross(np.stack([np.asarray(i)[::-1] for i in images]))
    return np.asarray(images[0])


@dataclass(frozen=True)
class Display:
    """A compared view laid out for the eye (a cube map as its cross): traced and GPU
    radiance, the largest channel of their difference, the edge pixels, and the
    difference at which the heat map saturates (the radiance tolerance)."""

    traced: np.ndarray
    gpu: np.ndarray
    difference: np.ndarray
    edges: np.ndarray
    limit: float

    @classmethod
    def of(
        cls,
        views: geometry.ViewSet,
        traced: list[geometry.Images],
        gpu: list[geometry.Images],
        parts: list[geometry.Comparison],
    ) -> Display:
        return cls(
            display(views, [t.radiance for t in traced]),
            display(views, [g.radiance for g in gpu]),
            display(views, [np.max(c.difference, axis=-1) for c in parts]),
            display(views, [c.edge_mask for c in parts]) > 0.5,
            geometry.RADIANCE_TOLERANCE * views.scene.brightest(),
        )

    def comparison_png(self) -> bytes:
        return comparison_png(self.traced, self.gpu, self.difference, self.limit, self.edges)


@dataclass
class GeometryMeasured:
    setup: GeometrySetup
    compiled: geometry.CompiledScene
    views: list[geometry.ViewSet]
    traced: list[list[geometry.Images]]
    effect: str = "geometry"
    summaries: list[dict[str, Any]] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)

    @property
    def failures(self) -> list[str]:
        return []  # no budget to choose within: its checks are the GPU rows

    def shader(self, context: RunContext) -> ShaderPart | None:
        return None

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        context.progress("rasterising the scene's views on the GPU and comparing")
        rows = []
        for views, traced in zip(self.views, self.traced, strict=True):
            gpu = geometry.gpu_set(views)
            parts = compare_set(views, traced, gpu)
            summary = geometry.summarise(parts)
            self.summaries.append({"view": views.name, "size": view_label(views), **summary})
            for check, measured, limit in view_checks(summary):
                rows.append(
                    CheckRow(
                        self.effect,
                        views.name,
                        view_label(views),
                        _RASTERISER,
                        check,
                        measured,
                        limit,
                    )
                )
            self.figures.append(
                Figure(
                    f"geometry_{views.name.replace(':', '_')}.png",
                    Display.of(views, traced, gpu, parts).comparison_png(),
                    f"{views.name} ({view_label(views)}): traced (float64), GPU (float32), and "
                    "their radiance difference (black: none; white: the tolerance or more; blue: "
                    "edge pixels, not compared).",
                    f"The {views.name} view traced and rasterised, with the difference",
                )
            )
        return rows

    def summary_rows(self) -> list[str]:
        lines = [
            "",
            "| view | size | edge pixels | mismatched | max distance error | max radiance error |",
            "|---|---|---|---|---|---|",
        ]
        for s in self.summaries:
            lines.append(
                f"| {s['view']} | {s['size']} | {s['edge_fraction']:.1%} "
                f"| {s['mismatch'] + s['boundary']} "
                f"| {s['distance_error']:.2g} | {s['radiance_error']:.2g} |"
            )
        return lines

    def choice_rows(self) -> list[ChoiceRow]:
        return []  # it checks the views and chooses nothing

    def results(self) -> dict[str, Any]:
        c = self.compiled
        return {
            "shapes": list(c.shape_names),
            "triangles": len(c.triangles),
            "spheres": len(c.sphere_radius),
            "tolerances": {
                "distance": geometry.DISTANCE_TOLERANCE,
                "radiance": geometry.RADIANCE_TOLERANCE,
                "normal": geometry.NORMAL_TOLERANCE,
                "edge_fraction": geometry.EDGE_LIMIT,
                "mismatch_fraction": geometry.MISMATCH_LIMIT,
            },
            "views": self.summaries,
        }

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        head = [
            "view",
            "size",
            "pixels",
            "edge",
            "mismatched",
            "compared",
            "distance",
            "radiance",
            "normal",
            "verdict",
        ]
        verdict: dict[str, bool] = {}
        for row in rows:
            verdict[row.item] = verdict.get(row.item, True) and row.passed
        table = [
            [
                s["view"],
                s["size"],
                s["pixels"],
                f"{s['edge']} ({s['edge_fraction']:.1%})",
                s["mismatch"] + s["boundary"],
                s["compared"],
                f"{s['distance_error']:.2g}",
                f"{s['radiance_error']:.2g}",
                f"{s['normal_error']:.2g}",
                "pass" if verdict.get(s["view"], False) else "FAIL",
            ]
            for s in self.summaries
        ]
        c = self.compiled
        paragraphs = [
            f"The scene's {len(c.shape_names)} shapes ({len(c.triangles)} triangles and "
            f"{len(c.sphere_radius)} exact spheres) are traced in float64 by the JAX tracer "
            "and rasterised on the GPU in float32, one ray per pixel centre; cube maps see "
            "the environment alone (metals left out).",
            "Edge pixels (their corners see another shape or pattern piece than their centre) "
            f"are counted, not compared, and must stay below {geometry.EDGE_LIMIT:.0%}; "
            f"mismatched pixels (another shape, or the other side of a pattern edge within "
            f"float32) below {geometry.MISMATCH_LIMIT:g} of the view. Every other pixel must "
            f"agree in distance to {geometry.DISTANCE_TOLERANCE:g} (relative), radiance to "
            f"{geometry.RADIANCE_TOLERANCE:g} of the scene's brightest, normal to "
            f"{geometry.NORMAL_TOLERANCE:g}.",
        ]
        return table_section(
            "Scene geometry: GPU renders against the exact tracer",
            paragraphs,
            head,
            table,
            self.figures,
            self.results(),
        )


@dataclass(frozen=True)
class GeometrySetup:
    scene: geometry.SceneGeometry
    effect: str = "geometry"

    def measure(self, context: RunContext) -> GeometryMeasured:
        context.progress("tracing the scene's views")
        compiled = self.scene.compile()
        views = geometry.scene_views(self.scene, compiled)
        return GeometryMeasured(self, compiled, views, [geometry.traced_set(v) for v in views])
