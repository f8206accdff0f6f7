"""The vpl effect's table (thesis IV) in a scene file (schema: docs/scenes.md "Virtual
point lights"): the VPL counts, thresholds τ and modes to choose from, the clamp, the
resolution, the reference's samples and the budget. Reading it imports nothing heavy, so
a bad scene is refused before any work; the measurement is :mod:`._vpl_effect`'s."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from shadefit import geometry, vpl
from shadefit.fits import Budget

from ._schema import Node

if TYPE_CHECKING:
    from ._effect import RunContext
    from ._vpl_effect import VplMeasured

__all__ = [
    "BUDGET_KEYS",
    "MODE_GRAMMAR",
    "VPL",
    "VplEffect",
    "VplSetup",
    "knob",
    "parse_knob",
    "parse_mode",
]

#: Defaults of the scene's ``[vpl]`` table.
COUNTS = (256, 1024, 4096)
TAUS = (0.0, 0.005, 0.02)
MODES = ("unoccluded", "skip:0.5", "ratio:6", "ratio:8")
EPSILON = 0.01
RESOLUTION = (64, 64)
REFERENCE_SAMPLES = 512
SEED = 1
#: Bounds on a scene's lists and sizes (every count is bounded: the run's time and
#: memory grow with pixels × VPLs and pixels × samples).
MAX_LIST = 12
MAX_STRIDE = 1000
MAX_PIXELS = 1 << 16
MAX_PAIRS = 1 << 26
#: The scene's budget keys, and the metrics they bound (``rays_saved`` is a floor).
BUDGET_KEYS = ("relative_rmse", "added_rmse", "rays_saved")


#: What a mode is (every error states it).
MODE_GRAMMAR = (
    "a mode is unoccluded, ward, drop, skip:P (P a probability, 0–1) or ratio:K (K a whole "
    f"number, 1–{MAX_STRIDE})"
)
_WHOLE = re.compile(r"^[0-9]{1,6}$")
_NUMBER = re.compile(r"^[-+]?([0-9]+([.][0-9]*)?|[.][0-9]+)([eE][-+]?[0-9]+)?$")


def parse_mode(text: str) -> vpl.Settings:
    """``unoccluded``, ``ward``, ``drop``, ``skip:P`` or ``ratio:K`` as settings (τ and
    ε zero); a ValueError names what is wrong and states :data:`MODE_GRAMMAR`."""
    name, colon, value = text.partition(":")
    if name == "skip":
        if not _NUMBER.match(value) or not 0.0 <= float(value) <= 1.0:
            raise ValueError(f"{text!r}: skip takes a probability, skip:P; {MODE_GRAMMAR}")
        return vpl.Settings(0.0, 0.0, "skip", float(value))
    if name == "ratio":
        if not _WHOLE.match(value) or not 1 <= int(value) <= MAX_STRIDE:
            raise ValueError(f"{text!r}: ratio takes a stride, ratio:K; {MODE_GRAMMAR}")
        return vpl.Settings(0.0, 0.0, "ratio", stride=int(value))
    if name not in ("unoccluded", "ward", "drop"):
        raise ValueError(f"unknown mode {name!r}; {MODE_GRAMMAR}")
    if colon:
        raise ValueError(f"{text!r}: {name} takes no parameter; {MODE_GRAMMAR}")
    return vpl.Settings(0.0, 0.0, name)


def knob(count: int, tau: float, mode: str) -> str:
    """``512:0.001:ward``; τ = 0 traces every pair, whatever the mode (``512:0``)."""
    return f"{count}:0" if tau == 0 else f"{count}:{tau:g}:{mode}"


def parse_knob(text: str) -> tuple[int, float, str | None]:
    """The VPL count, τ and mode (None for τ = 0) of a :func:`knob`."""
    count, tau, *mode = text.split(":", 2)
    return int(count), float(tau), mode[0] if mode else None


@dataclass(frozen=True)
class VplSetup:
    scene: geometry.SceneGeometry
    budget: Budget
    counts: tuple[int, ...]
    taus: tuple[float, ...]
    modes: tuple[str, ...]
    epsilon: float
    resolution: tuple[int, int]
    samples: int
    seed: int
    drop: float
    effect: str = "vpl"
    #: Shader targets beyond the GLSL whose functions are checked against it.
    targets: tuple[str, ...] = ()

    def measure(self, context: RunContext) -> VplMeasured:
        from ._vpl_effect import measure_vpl

        return measure_vpl(self, context)


def _list(table: Node, key: str, default: tuple[Any, ...], read: Any) -> tuple[Any, ...]:
    if not table.has(key):
        return default
    node = table.get(key)
    if not isinstance(node.value, list) or not node.value:
        raise node.error(f"expected a non-empty list of {key}")
    if len(node.value) > MAX_LIST:
        raise node.error(f"at most {MAX_LIST} {key}; got {len(node.value)}")
    values = tuple(read(node.child(str(i), v)) for i, v in enumerate(node.value))
    for index, value in enumerate(values):
        if value in values[:index]:
            raise node.child(str(index), node.value[index]).error(f"{value!r} is listed twice")
    return values


def _mode(node: Node) -> str:
    text = node.text()
    try:
        parse_mode(text)
    except ValueError as error:
        raise node.error(str(error)) from None
    return text


class VplEffect:
    """Reads the ``[vpl]`` table of a scene (schema: docs/scenes.md "Virtual point
    lights")."""

    name = "vpl"
    scene_tables: tuple[str, ...] = ("vpl",)

    def read_scene(self, root: Node, scene: geometry.SceneGeometry | None = None) -> VplSetup:
        table = root.require("vpl", "the vpl effect's table").table(
            (
                "budget",
                "counts",
                "taus",
                "modes",
                "epsilon",
                "resolution",
                "reference_samples",
                "seed",
                "drop",
            )
        )
        if scene is None:
            raise table.error("vpl needs the scene's geometry: a [room] with its shapes")
        if scene.camera is None:
            raise table.error("vpl renders the [camera]'s view: add one")
        if not scene.lights:
            raise table.error("vpl shoots light paths from the scene's [[lights]]: add one")
        if not any(s.kind == "diffuse" and max(s.albedo) > 0 for s in scene.surfaces.values()):
            raise table.error("vpl lights diffuse surfaces: the scene has none with albedo > 0")
        budget_node = table.require(
            "budget", "{ relative_rmse = ..., added_rmse = ..., rays_saved = ... }"
        )
        budget_node.table(BUDGET_KEYS)
        if not budget_node.value:
            raise budget_node.error(f"bound at least one of {', '.join(BUDGET_KEYS)}")
        bounds: dict[str, float] = {}
        for key in ("relative_rmse", "added_rmse"):
            if budget_node.has(key):
                bounds[key] = budget_node.get(key).number()
        if budget_node.has("rays_saved"):
            floor = budget_node.get("rays_saved").real(0.0, 1.0)
            if floor >= 1.0:
                raise budget_node.get("rays_saved").error(
                    "a floor on the share of rays saved below 1 (1 would trace none)"
                )
            bounds["rays_traced"] = 1.0 - floor
        counts = _list(table, "counts", COUNTS, lambda n: n.integer(1, vpl.MAX_VPLS))
        taus = _list(table, "taus", TAUS, lambda n: n.real(0.0, 1.0))
        modes = _list(table, "modes", MODES, _mode)
        epsilon = table.get("epsilon", EPSILON).real(0.0, 1e6)
        resolution: tuple[int, int] = RESOLUTION
        if table.has("resolution"):
            node = table.get("resolution")
            if not isinstance(node.value, list) or len(node.value) != 2:
                raise node.error("expected [width, height]")
            w, h = (node.child(str(i), v).integer(1, 4096) for i, v in enumerate(node.value))
            if w * h > MAX_PIXELS:
                raise node.error(f"at most {MAX_PIXELS} pixels; got {w} × {h}")
            resolution = (w, h)
        pixels = resolution[0] * resolution[1]
        if pixels * max(counts) > MAX_PAIRS:
            raise table.get("counts", list(counts)).error(
                f"{pixels} pixels × {max(counts)} VPLs is over {MAX_PAIRS} pairs (full "
                "visibility traces each): fewer VPLs or a smaller resolution"
            )
        samples_node = table.get("reference_samples", REFERENCE_SAMPLES)
        samples = samples_node.integer(1, vpl.MAX_SAMPLES)
        if pixels * samples > MAX_PAIRS:
            raise samples_node.error(
                f"{pixels} pixels × {samples} samples is over {MAX_PAIRS} paths: fewer samples "
                "or a smaller resolution"
            )
        seed = table.get("seed", SEED).integer(0, 2**31 - 1)
        drop = table.get("drop", 0.0).real(0.0, 0.999)
        return VplSetup(
            scene,
            Budget(bounds),
            tuple(counts),
            tuple(sorted(taus)),
            tuple(modes),
            epsilon,
            resolution,
            samples,
            seed,
            drop,
        )

    def read_gate(self, table: Node) -> VplSetup:
        raise table.error(
            "vpl is gated through its scene: `shadefit run SCENE` checks and gates it (exit "
            "status 1 on a breach), since it needs the scene's geometry and lights"
        )


VPL = VplEffect()
