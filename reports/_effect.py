"""The one interface every effect gives ``shadefit run`` and ``shadefit gate``
(DESIGN.md "Architecture", 5). Fresnel (thesis I) is its first implementation; the
reflection, clustering and VPL effects (II–IV) plug in the same way.

An :class:`Effect` reads its tables of a scene file, or of a gate file, into an
:class:`EffectSetup`. A setup may check what needs the scene traced but no effect's work
first (:class:`Preflighted`). The setup measures its candidates (fits, errors against the
effect's reference, costs) and chooses within the budgets (:func:`fits.choose`),
giving :class:`Measured`: its part of the scene's one shader file, its GPU checks (run on
that whole file), its report section and its part of results.json. The run and the gate
know nothing else of an effect.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from shadefit.fits import ShaderPart, assemble_shader, metal_identifier
from shadefit.fresnel import ColourSettings, metal_label

from ._plotting import Plotter, _serial

if TYPE_CHECKING:
    from shadefit._background import Background
    from shadefit.geometry import SceneGeometry

    from ._schema import Node

__all__ = [
    "EFFECT_TITLES",
    "STUDIES_LEFT_OUT",
    "CheckRow",
    "ChoiceRow",
    "Effect",
    "EffectSetup",
    "Figure",
    "Measured",
    "Preflighted",
    "RunContext",
    "Section",
    "shader_file",
]

Progress = Callable[[str], None]

#: Each effect's heading in summary.md and in the report's contents.
EFFECT_TITLES = {
    "image": "The frame: the camera view drawn three ways",
    "geometry": "Geometry: every view traced and rendered",
    "fresnel": "Fresnel (thesis I)",
    "reflect": "Reflections from distance impostors (thesis II)",
    "refract": "Refraction through glass by distance impostors",
    "clustering": "Glossy and diffuse reflections from clusters (thesis III)",
    "vpl": "Virtual point lights (thesis IV)",
}
#: What ``--no-studies`` leaves out, per effect (the report and results.json say so).
STUDIES_LEFT_OUT = {
    "reflect": "the resolution, reflector-size and offset studies",
    "clustering": "the lobe, visibility, offset and prototype-box studies",
    "vpl": "the chosen setting's serial and parallel wall times at every τ > 0",
}


@dataclass(frozen=True)
class RunContext:
    """What every effect of one run or gate shares."""

    name: str  # the scene's (or the gate file's) name
    command: str
    version: str
    settings: ColourSettings
    glsl: str  # the GLSL target of the shader file
    progress: Progress
    plot: Plotter = _serial  # draws figures, in worker processes during a run
    #: The run's shader file in each further target (hlsl, msl, wgsl): every effect's
    #: part, as written beside the GLSL file; effects check their functions in them.
    target_files: Mapping[str, str] = field(default_factory=dict)
    #: False: the effects measure what the choices and the checks need and leave their
    #: studies out (``shadefit run --no-studies``; :data:`STUDIES_LEFT_OUT`).
    studies: bool = True
    #: The effects measured before this one (effect → its measured result), for an effect
    #: that uses another's choice: a glass of a ``[materials]`` glass weighs by the
    #: fresnel effect's emitted function. The run measures fresnel first.
    measured: Mapping[str, Any] = field(default_factory=dict)
    #: Where an effect may start work that a later step collects (the clustering
    #: receivers' frame references, during the GPU checks); None computes it then.
    background: Background | None = None


@dataclass(frozen=True)
class CheckRow:
    """One GPU check of one emitted function against its limit (the gate's row, a JUnit
    test case, a row of results.json)."""

    effect: str
    item: str  # material or metal
    candidate: str  # model or knob setting
    function: str  # the GLSL function checked
    check: str
    measured: float
    limit: float
    #: What ran the function, where a row names it (a further target's: the WebGPU
    #: adapter that ran the WGSL, :func:`glrun.target_runner`).
    ran_on: str = ""

    @property
    def passed(self) -> bool:
        return bool(math.isfinite(self.measured) and self.measured <= self.limit)

    def as_dict(self) -> dict[str, Any]:
        return {
            "effect": self.effect,
            "item": self.item,
            "candidate": self.candidate,
            "function": self.function,
            "check": self.check,
            "measured": self.measured if math.isfinite(self.measured) else str(self.measured),
            "limit": self.limit,
            "passed": self.passed,
            **({"ran_on": self.ran_on} if self.ran_on else {}),
        }


@dataclass(frozen=True)
class ChoiceRow:
    """What was chosen for one item of an effect (a material, a reflector, a receiver,
    the camera): a row of the report's first table, which answers what a user opens it
    for. ``error`` is the chosen candidate's, measured where the effect gates it (on
    the GPU for theses II–IV, the fit's own for thesis I, which the GPU reproduces)."""

    effect: str
    item: str
    budget: str
    chosen: str  # the emitted candidate; ``met`` says whether it meets the budget
    met: bool
    cost: str
    error: str


@dataclass(frozen=True)
class Figure:
    """A PNG figure: its file name under figures/, its bytes, caption and alt text."""

    name: str
    png: bytes
    caption: str
    alt: str


@dataclass(frozen=True)
class Section:
    """An effect's part of report.html: its template (``reports/templates/``, rendered
    with autoescape), the values the template reads, and its figures."""

    template: str
    values: dict[str, Any]
    figures: tuple[Figure, ...]
    results: dict[str, Any]  # the numbers behind the page, for results.json
    #: Further output files (name, bytes), e.g. the sample rays behind every statistic.
    files: tuple[tuple[str, bytes], ...] = ()


def metal_fresnel(materials: Node, material: str, what: str) -> tuple[str, str]:
    """The metal of the scene's ``[materials.<material>]`` (``"Au"`` or ``"Au@Johnson"``)
    and the fresnel effect's GLSL function for it (``fresnel_au``), for the effects that
    multiply by it; ``what`` names the material in the error when it is missing."""
    node = materials.require(material, what)
    metal = node.get("metal").text()
    dataset = node.get("dataset", "").text()
    spec = f"{metal}@{dataset}" if dataset else metal
    return spec, f"fresnel_{metal_identifier(*metal_label(spec))}"


def table_section(
    title: str,
    paragraphs: Sequence[str],
    head: Sequence[str],
    rows: Sequence[Sequence[Any]],
    figures: Sequence[Figure],
    results: dict[str, Any],
    files: Sequence[tuple[str, bytes]] = (),
    folds: Sequence[tuple[str, str]] = (),
) -> Section:
    """A section of the shared table template (``table.html.j2``): a title, paragraphs,
    one table and the figures below it. ``folds`` (label, file-name prefix) put each
    item's figures (a reflector's, a receiver's) in a fold of their own (``<details>``),
    closed when the page opens; the other figures stay open below the table."""
    owner: dict[str, int] = {}  # each figure to its longest matching prefix's fold
    for f in figures:
        matches = [
            (len(prefix), i) for i, (_, prefix) in enumerate(folds) if f.name.startswith(prefix)
        ]
        if matches:
            owner[f.name] = max(matches)[1]
    folded = [
        (label, [f for f in figures if owner.get(f.name) == i])
        for i, (label, _) in enumerate(folds)
    ]
    inside = set(owner)
    return Section(
        "table.html.j2",
        {
            "title": title,
            "paragraphs": list(paragraphs),
            "head": list(head),
            "rows": [list(r) for r in rows],
            "figures": [f for f in figures if f.name not in inside],
            "folds": [(label, group) for label, group in folded if group],
        },
        tuple(figures),
        results,
        tuple(files),
    )


class Measured(Protocol):
    """An effect's candidates, measured and chosen."""

    @property
    def effect(self) -> str:
        """The effect's name."""
        ...

    @property
    def failures(self) -> list[str]:
        """``"gold: no model meets ..."`` for each budget no candidate met."""
        ...

    def shader(self, context: RunContext) -> ShaderPart | None:
        """Its share of the scene's shader file: only what was chosen (None: it emits
        nothing, as the scene geometry's checks)."""
        ...

    def gpu_checks(self, glsl: str, context: RunContext) -> list[CheckRow]:
        """Run its functions of the whole shader file ``glsl`` on the GPU."""
        ...

    def section(self, glsl: str, rows: Sequence[CheckRow], context: RunContext) -> Section:
        """Its report section and the numbers of its results.json part."""
        ...

    def summary_rows(self) -> list[str]:
        """Its lines of summary.md (Markdown)."""
        ...

    def choice_rows(self) -> list[ChoiceRow]:
        """What it chose for each of its items, for the report's first table (none for
        an effect that chooses nothing, as the geometry's checks)."""
        ...

    def results(self) -> dict[str, Any]:
        """Its choices and candidates for results.json."""
        ...


class EffectSetup(Protocol):
    """An effect as a scene or gate file configured it."""

    @property
    def effect(self) -> str: ...

    def measure(self, context: RunContext) -> Measured: ...


@runtime_checkable
class Preflighted(Protocol):
    """A setup with checks that need the scene traced but no effect's work (a shape the
    camera does not see): ``shadefit run`` calls :meth:`preflight` of every such setup
    before any setup measures, so such a scene is refused in seconds."""

    def preflight(self) -> None: ...


class Effect(Protocol):
    """An effect: its name (its table in scene and gate files) and how it reads them."""

    name: str
    #: Top-level tables of a scene that belong to it.
    scene_tables: tuple[str, ...]

    def read_scene(self, root: Node, scene: SceneGeometry | None = None) -> EffectSetup:
        """Validate its tables of the scene ``root`` (``scene``: its geometry, read first,
        for the effects that stand on it)."""
        ...

    def read_gate(self, table: Node) -> EffectSetup:
        """Validate its table of a gate file: every candidate to be emitted and checked
        against its own budget."""
        ...


def shader_file(measured: Sequence[Measured], context: RunContext) -> str:
    """The one shader file of a run or gate: every effect's part, one header, in the
    target of ``context.glsl`` (a GLSL version, or hlsl, msl, wgsl)."""
    return assemble_shader(
        [part for m in measured if (part := m.shader(context)) is not None],
        version=context.version,
        command=context.command,
        settings=context.settings,
        target=context.glsl,
    )
