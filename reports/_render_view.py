"""``shadefit render``: one view of a scene (its camera, or the cube map from a reference
point) traced exactly and rasterised on the GPU, written as OpenEXR (the numbers) and
PNG (for the eye) with their per-pixel difference, and ``render.json`` with the
comparison's figures. The folder is written like a run's (:mod:`._folders`): checked
before the work, replaced in one step when complete.

Files: ``reference.exr`` and ``gpu.exr`` (channels R, G, B: radiance; Z: distance from
the eye, +inf where nothing is seen; id: shape id + 1, 0 for nothing), ``difference.exr``
(R, G, B: |GPU − reference|; edge: 1 on edge pixels, not compared), and a PNG of each.
A cube map's EXRs stack its faces top to bottom in GL's order (+X, −X, +Y, −Y, +Z, −Z),
each face's row t = 0 on top (GL's storage order: an engine loads each block as a face
as it is); its PNGs show the cross.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shadefit import geometry, glrun
from shadefit.fresnel import DataError

from ._folders import Staging, check_output_folder
from ._geometry_effect import Display, compare_set, view_checks, view_label
from ._images import exr_bytes, heat_png, radiance_png
from ._scene import Scene

__all__ = ["RenderResult", "default_render_folder", "render_view"]


@dataclass(frozen=True)
class RenderResult:
    view: str
    summary: dict[str, Any]
    checks: list[dict[str, Any]]
    folder: Path

    @property
    def passed(self) -> bool:
        return all(c["passed"] for c in self.checks)


def default_render_folder(scene: Scene, view: str) -> Path:
    return Path("out") / f"{scene.name}-render-{view.replace(':', '-')}"


def _stack(views: geometry.ViewSet, images: list[np.ndarray]) -> np.ndarray:
    """The EXR layout: one image, or the six faces top to bottom, each with its row t = 0
    on top (GL's storage order: the file's first row is face +X's t = 0), returned in the
    row order of every image here (row 0 at the bottom; exr_bytes writes the last row
    first). A face's image row ``r`` is its texel row t = r (:func:`geometry.cube_views`)."""
    if not views.cube:
        return images[0]
    return np.concatenate([np.asarray(i) for i in images])[::-1]


def _exr(views: geometry.ViewSet, images: list[geometry.Images], comments: dict[str, str]) -> bytes:
    radiance = _stack(views, [i.radiance for i in images])
    return exr_bytes(
        {
            "R": radiance[..., 0],
            "G": radiance[..., 1],
            "B": radiance[..., 2],
            "Z": _stack(views, [i.distance for i in images]),
            "id": _stack(views, [i.shape + 1 for i in images]),
        },
        comments,
    )


def render_view(
    scene: Scene,
    view: str,
    folder: Path,
    command: str,
    version: str,
    progress: Callable[[str], None] | None = None,
    *,
    replace: bool = False,
) -> RenderResult:
    """Trace and rasterise ``view`` (``camera`` or ``cube:POINT``) of ``scene`` and
    write the images into ``folder`` (checked first, like ``shadefit run``'s)."""
    say = progress or (lambda _: None)
    if scene.geometry is None:
        raise DataError(f"{scene.source}: the scene has no [room]: there is nothing to render")
    compiled = scene.geometry.compile()
    try:
        views = geometry.view_set(scene.geometry, compiled, view)
    except ValueError as error:
        raise DataError(f"--view {view}: {error} (scene {scene.source})") from None
    folder = check_output_folder(folder, replace)
    staging = Staging.open(folder)
    try:
        glrun.gl_context()
        say(f"tracing {view}")
        traced = geometry.traced_set(views)
        say(f"rasterising {view} on the GPU")
        gpu = geometry.gpu_set(views)
        say("comparing")
        parts = compare_set(views, traced, gpu)
        summary = {"view": view, "size": view_label(views), **geometry.summarise(parts)}
        checks = [
            {"check": name, "measured": measured, "limit": limit, "passed": bool(measured <= limit)}
            for name, measured, limit in view_checks(summary)
        ]
        comments = {"software": f"shadefit {version}", "command": command, "view": view}
        diff = _stack(views, [c.difference for c in parts])
        shown = Display.of(views, traced, gpu, parts)
        files: dict[str, str | bytes] = {
            "reference.exr": _exr(views, traced, comments),
            "gpu.exr": _exr(views, gpu, comments),
            "difference.exr": exr_bytes(
                {
                    "R": diff[..., 0],
                    "G": diff[..., 1],
                    "B": diff[..., 2],
                    "edge": _stack(views, [c.edge_mask.astype(np.float32) for c in parts]),
                },
                comments,
            ),
            "reference.png": radiance_png(shown.traced),
            "gpu.png": radiance_png(shown.gpu),
            "difference.png": heat_png(shown.difference, shown.limit, shown.edges),
            "comparison.png": shown.comparison_png(),
        }
        document = {
            "schema": "shadefit.render/1",
            "shadefit_version": version,
            "command": command,
            "scene": scene.source,
            "view": view,
            "device": glrun.gl_context().info.describe(),
            "shapes": list(compiled.shape_names),
            "difference_png_limit": shown.limit,
            "summary": summary,
            "checks": checks,
        }
        files["render.json"] = json.dumps(document, indent=1, allow_nan=False) + "\n"
        say(f"writing {folder}")
        staging.commit(files, version)
    except BaseException:
        staging.discard()
        raise
    return RenderResult(view, summary, checks, folder)
