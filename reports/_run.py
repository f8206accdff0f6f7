"""``shadefit run``: a scene's cheapest shaders that meet its budgets, proven on the GPU.

Generic over effects (:mod:`._effect`): each effect of the scene measures its candidates
and chooses within its budgets; their parts make one shader file, on which every effect
runs its GPU checks; then the report, results.json and summary.md. Outputs go to a new
folder that replaces the old one only when complete (:mod:`._folders`), so a failed run
leaves the previous outputs.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from shadefit import glrun
from shadefit._background import Background
from shadefit.fits import target_language

from ._effect import EFFECT_TITLES, STUDIES_LEFT_OUT, Preflighted, RunContext, shader_file
from ._folders import Staging, check_output_folder
from ._frame import measure_frame
from ._html import report_html
from ._plotting import plotter
from ._results import EffectOutcome, RunResult
from ._scene import Scene

__all__ = ["SHADER_FILE", "run_scene"]

#: The scene's one shader file (named for its first effect while Fresnel is the only one).
SHADER_FILE = "fresnel.glsl"


def _summary(result: RunResult, command: str, left_out: dict[str, str]) -> str:
    lines = [
        f"# shadefit run: {result.scene.name}",
        "",
        f"Scene `{result.scene.source}`, GLSL {result.scene.glsl}, checked on {result.device}.",
        f"Command: `{command}`",
        "",
    ]
    if left_out:
        lines += [
            "Left out (--no-studies): "
            + "; ".join(f"{effect}: {what}" for effect, what in left_out.items())
            + ".",
            "",
        ]
    # The frame first (what the emitted file draws against the truth), then each effect.
    ordered = sorted(result.outcomes, key=lambda o: o.measured.effect != "image")
    for outcome in ordered:
        rows = outcome.measured.summary_rows()
        while rows and not rows[0].strip():
            rows = rows[1:]
        if rows:  # a heading per table, blank lines around it (Markdown joins tables)
            lines += [f"## {EFFECT_TITLES.get(outcome.measured.effect, outcome.measured.effect)}"]
            lines += ["", *rows, ""]
    lines += [
        f"Result: {result.verdict} (see results.json).",
        "",
        "Figures and every candidate: report.html.",
        "",
    ]
    return "\n".join(lines)


def run_scene(
    scene: Scene,
    folder: Path | None,
    command: str,
    version: str,
    progress: Callable[[str], None] | None = None,
    *,
    workers: int = 0,
    replace: bool = False,
    studies: bool = True,
) -> RunResult:
    """Measure, choose, emit, check on the GPU and write the outputs of ``scene`` into
    ``folder``, which must be new, empty or an earlier run's (``replace`` replaces any
    folder; :mod:`reports._folders`): checked, and its staging folder made, before any
    work. ``folder=None`` writes nothing: the result's ``results`` is what results.json
    would hold. The figures are drawn by ``workers`` processes
    (:func:`reports.figure_workers` for every core; 0 draws them here, see
    :mod:`reports._plotting`). ``studies=False`` leaves out what the choices and the
    checks do not need (:data:`reports._effect.STUDIES_LEFT_OUT`), saying so in the
    report, summary.md and results.json."""
    staging = None
    try:
        if folder is not None:
            staging = Staging.open(check_output_folder(folder, replace))
        gl = glrun.gl_context()  # fail early, before any fitting
        for target in scene.targets:  # and each further target's tool chain
            try:
                glrun.target_tools(target_language(target)[0].name)
            except glrun.ToolMissingError as error:
                raise glrun.ToolMissingError(
                    f"{scene.source}: `glsl` lists {target}, whose checks need it: {error}"
                ) from None
        # Figure workers start now and import while the fits run; the background thread
        # is stopped and joined before the staging folder is discarded or committed.
        with plotter(workers) as plot, Background() as background:
            context = RunContext(
                scene.name,
                command,
                version,
                scene.settings,
                scene.glsl,
                progress or (lambda _: None),
                plot,
                studies=studies,
                background=background,
            )
            return _run(scene, staging, context, gl.info.describe())
    except BaseException:
        if staging is not None:
            staging.discard()
        raise


def _run(scene: Scene, staging: Staging | None, context: RunContext, device: str) -> RunResult:
    command, version = context.command, context.version
    folder = None if staging is None else staging.folder
    # Fresnel first: the others may use its choices (RunContext.measured).
    order = sorted(range(len(scene.setups)), key=lambda i: scene.setups[i].effect != "fresnel")
    for setup in scene.setups:  # refusals that need the scene traced, before any work
        if isinstance(setup, Preflighted):
            setup.preflight()
    done: dict[int, Any] = {}
    for i in order:
        earlier = {m.effect: m for m in done.values()}
        done[i] = scene.setups[i].measure(replace(context, measured=earlier))
    measured = [done[i] for i in range(len(scene.setups))]
    # A scene of geometry alone emits nothing: its checks run without a shader file.
    emits = any(m.shader(context) is not None for m in measured)
    glsl = shader_file(measured, context) if emits else ""
    # The scene's further targets: the same parts in HLSL, Metal, WGSL (their effects
    # check each function against the GLSL among their GPU checks).
    in_targets = {
        t: shader_file(measured, replace(context, glsl=t)) for t in scene.targets if emits
    }
    others = {
        f"{Path(SHADER_FILE).stem}{target_language(t)[0].suffix}": text
        for t, text in in_targets.items()
    }
    context = replace(context, target_files=in_targets)
    outcomes = []
    for m in measured:
        rows = tuple(m.gpu_checks(glsl, context))
        outcomes.append(EffectOutcome(m, rows, m.section(glsl, rows, context)))
    # The frame: the camera view drawn by the emitted file, against the exact image and
    # the engine's default (after the effects' checks, whose GPU textures it draws with).
    if scene.geometry is not None:
        frame = measure_frame(scene.geometry, measured, glsl, scene.image_budget, context)
        if frame is not None:
            rows = tuple(frame.gpu_checks(glsl, context))
            outcomes.append(EffectOutcome(frame, rows, frame.section(glsl, rows, context)))
    result = RunResult(scene, tuple(outcomes), device, folder)
    left_out = (
        {}
        if context.studies
        else {
            m.effect: STUDIES_LEFT_OUT[m.effect] for m in measured if m.effect in STUDIES_LEFT_OUT
        }
    )
    document: dict[str, Any] = {
        "schema": "shadefit.run/2",
        "shadefit_version": version,
        "command": command,
        "scene": scene.source,
        "name": scene.name,
        "device": result.device,
        "glsl": scene.glsl,
        "targets": list(scene.targets),
        "colour": scene.settings.describe(),
        "passed": result.passed,
        "verdict": result.verdict,
        "effects": {o.measured.effect: o.section.results for o in outcomes},
        "studies_left_out": left_out,
        "gate": [row.as_dict() for row in result.rows],
        "figures": sorted(f"figures/{f.name}" for o in outcomes for f in o.section.figures),
        "files": sorted([*others, *(name for o in outcomes for name, _ in o.section.files)]),
    }
    result = replace(result, results=document)
    if staging is None:
        return result
    context.progress(f"writing {staging.folder}")
    staging.commit(
        {
            **({SHADER_FILE: glsl} if glsl else {}),
            **others,
            "results.json": json.dumps(document, indent=1, allow_nan=False) + "\n",
            "summary.md": _summary(result, command, left_out),
            "report.html": report_html(result, command, version),
            **{f"figures/{f.name}": f.png for o in outcomes for f in o.section.figures},
            **{name: data for o in outcomes for name, data in o.section.files},
        },
        version,
    )
    return result
