"""The Python API: the command line's main jobs as functions that return values and print
nothing (issue 26). Re-exported by :mod:`shadefit`, which imports this module on first
use, so ``import shadefit`` stays light.

Conventions (docs/conventions.md): ``cos_theta`` is the cosine of the incidence angle in
[0, 1]; colours are linear RGB of the working space of ``settings`` (default linear sRGB,
D65, CIE 1931 2°), a perfect reflector being (1, 1, 1), so a metal's reflectance may leave
the gamut (gold's red F0 above 1); wavelengths in nanometres.

>>> import shadefit
>>> gold = shadefit.load_metal("Au")
>>> gold.label
'Au@McPeak'
>>> shadefit.reflectance(gold, [1.0, 0.0]).round(3).tolist()  # normal incidence, grazing
[[1.053, 0.784, 0.343], [1.0, 1.0, 1.0]]
>>> fit = shadefit.fit(gold, "lazanyi")
>>> bool(fit.errors.worst < 0.02)
True
>>> print(shadefit.emit(fit, target="hlsl", bare=True).split("\\n")[0])
// shadefit ...: Fresnel approximations for metals (thesis result I).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shadefit import fits, fresnel, reports
from shadefit.data.options import FIT_SAMPLES, SHADER_TARGETS
from shadefit.fits import FitErrors, ModelFit
from shadefit.fresnel import ColourSettings, Metal

__all__ = [
    "ColourSettings",
    "Fit",
    "FitErrors",
    "Metal",
    "ModelFit",
    "emit",
    "fit",
    "load_metal",
    "reflectance",
    "run_scene",
]

FloatArray = NDArray[np.float64]
#: The command line recorded in the provenance of what the API emits.
API_COMMAND = "shadefit Python API"


def load_metal(spec: str | Path) -> Metal:
    """A metal by registry key (``"Au"``, its default dataset), key and dataset
    (``"Au@McPeak"``), or a refractiveindex.info YAML or CSV file of the user's.

    Raises :class:`shadefit.fresnel.UnknownNameError` for an unknown metal or dataset
    (with the close matches) and :class:`shadefit.fresnel.DataError` for a bad file,
    naming it.

    >>> shadefit.load_metal("ag").label
    'Ag@McPeak'
    >>> shadefit.load_metal("Aux")
    Traceback (most recent call last):
    ...
    shadefit.fresnel._errors.UnknownNameError: unknown metal 'Aux'; did you mean 'Au'? ...
    """
    return fresnel.load_material(str(spec))


def _metal(metal: Metal | str | Path) -> Metal:
    return metal if isinstance(metal, Metal) else load_metal(metal)


def reflectance(
    metal: Metal | str | Path,
    cos_theta: ArrayLike,
    *,
    spectral: bool = False,
    settings: ColourSettings | None = None,
) -> FloatArray:
    """The exact unpolarised reflectance of ``metal`` (float64) at every ``cos_theta``
    (any shape): the spectral reflectance projected to RGB, shape ``(..., 3)``, or with
    ``spectral=True`` per wavelength, shape ``(..., W)`` on ``settings.grid``
    (``settings.grid.wavelengths_nm``: 380–780 nm in 5 nm steps by default).

    DESIGN.md "I. Fresnel for metals" gives the formula (pbrt-v4's ``FrComplex``).

    >>> shadefit.reflectance("Ag", 1.0, spectral=True).shape
    (81,)
    """
    m = _metal(metal)
    settings = settings or ColourSettings()
    cos = np.asarray(cos_theta, dtype=np.float64)
    if not np.all(np.isfinite(cos)) or np.any((cos < 0.0) | (cos > 1.0)):
        raise ValueError(f"`cos_theta` must lie in [0, 1], got values in {_span(cos)}")
    if spectral:
        return fresnel.spectral_reflectance(m.constants.resample(settings.grid), cos)
    return fresnel.rgb_reflectance(m.constants, cos, settings)


def _span(values: FloatArray) -> str:
    finite = values[np.isfinite(values)]
    if finite.size < values.size:
        return "a NaN or infinite value"
    return f"[{finite.min():g}, {finite.max():g}]"


@dataclass(frozen=True, eq=False)
class Fit:
    """Models fitted to one metal's exact RGB curves, with what they were fitted on.

    ``models`` holds one :class:`shadefit.fits.ModelFit` per model requested, in order:
    its ``params`` (float32-exact, as the shader gets them) and ``errors``
    (:class:`shadefit.fits.FitErrors`: per channel ``max_abs``, ``rms``,
    ``hemispherical``, and ``delta_e_max``). ``params`` and ``errors`` are the first
    model's, the one :func:`emit` names ``fresnel_<metal>``.
    """

    metal: Metal
    models: tuple[ModelFit, ...]
    settings: ColourSettings
    method: str
    weighting: str
    samples: int

    @property
    def params(self) -> dict[str, np.ndarray]:
        return self.models[0].params

    @property
    def errors(self) -> FitErrors:
        return self.models[0].errors

    def model(self, name: str | None = None) -> ModelFit:
        """The fit of model ``name`` (default: the first)."""
        if name is None:
            return self.models[0]
        for fitted in self.models:
            if fitted.model == name:
                return fitted
        raise fresnel.unknown_name(f"model fitted to {self.metal.label}", name, self.names)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.model for m in self.models)

    def evaluate(self, cos_theta: ArrayLike, model: str | None = None) -> FloatArray:
        """Model ``model`` (default: the first) at every ``cos_theta``, shape ``(..., 3)``:
        its float32 parameters evaluated in float64, to compare with :func:`reflectance`.

        >>> f = shadefit.fit("Au", "schlick")
        >>> f.evaluate([0.0]).tolist()  # Schlick is 1 at grazing incidence
        [[1.0, 1.0, 1.0]]
        """
        chosen = self.model(model)
        cos = np.asarray(cos_theta, dtype=np.float64)
        with fresnel.float64():
            return np.asarray(fits.model(chosen.model).evaluate(cos, chosen.params))


def fit(
    metal: Metal | str | Path,
    model: str | Sequence[str] = "lazanyi",
    method: str = "lsq",
    *,
    weighting: str = "cos",
    samples: int = FIT_SAMPLES,
    settings: ColourSettings | None = None,
) -> Fit:
    """Fit ``model`` (one name of ``shadefit.fits.MODELS``, or several) to ``metal``'s
    exact reflectance per RGB channel, by ``method`` (``lsq``: weighted least squares;
    ``boundary``: the thesis's boundary conditions; ``minimax``), sampling ``samples``
    cosines weighted by ``weighting`` (``cos``, ``angle``, ``hemisphere``). Parameters are
    rounded to float32 before the errors are measured, as the GPU sees them.

    Unknown names raise :class:`shadefit.fresnel.UnknownNameError` before any work.

    >>> f = shadefit.fit("Cu", ["schlick", "f82"])
    >>> f.names, sorted(f.params)
    (('schlick', 'f82'), ['f0'])
    """
    m = _metal(metal)
    names = [model] if isinstance(model, str) else list(model)
    if not names:
        raise ValueError("`model`: expected a model name or a non-empty list of them")
    settings = settings or ColourSettings()
    fitted = fits.fit_models(m, names, method, "rgb", settings, weighting, samples)
    return Fit(m, tuple(fitted), settings, method, weighting, samples)


def emit(
    fitted: Fit | Sequence[Fit],
    target: str = "glsl330",
    *,
    bare: bool = False,
    command: str = API_COMMAND,
) -> str:
    """The shader source of ``fitted`` (one :class:`Fit` or several, of different metals,
    fitted with the same colour settings, method, weighting and samples: one file has one
    provenance) in ``target``: ``glsl330``, ``glsl300es``, ``glsl450``, ``hlsl``, ``msl`` or
    ``wgsl``. Each metal gets ``fresnel_<metal>`` (its first model) and
    ``fresnel_<metal>_<model>`` for every model; ``bare=True`` leaves out ``#version`` (or
    Metal's include) for pasting into a larger shader. ``command`` is recorded in the
    header as the provenance.

    >>> "vec3 fresnel_au(float cos_theta)" in shadefit.emit(shadefit.fit("Au", "schlick"))
    True
    """
    group = [fitted] if isinstance(fitted, Fit) else list(fitted)
    if not group:
        raise ValueError("`fitted`: nothing to emit (no fits)")
    first = group[0]
    for other in group[1:]:
        same = (other.settings, other.method, other.weighting, other.samples)
        if same != (first.settings, first.method, first.weighting, first.samples):
            raise ValueError(
                f"`fitted`: {other.metal.label} was fitted with other settings than "
                f"{first.metal.label} (colour settings, method, weighting and samples must "
                "agree: one file has one provenance)"
            )
    if target not in SHADER_TARGETS:
        target = fits.parse_target(target)  # "330", "300es", ...: named, or refused
    provenance = fits.Provenance(
        command=command,
        settings=first.settings,
        method=first.method,
        weighting=first.weighting,
        samples=first.samples,
        version=_version(),
    )
    metals = [fits.FittedMetal(f.metal, f.models) for f in group]
    return fits.emit_glsl(metals, provenance, target, version_line=not bare)


def _version() -> str:
    from shadefit import __version__

    return __version__


def run_scene(
    scene: str | Path | Mapping[str, Any] | None = None,
    *,
    out: str | Path | None = None,
    replace: bool = False,
    progress: Callable[[str], None] | None = None,
    studies: bool = True,
) -> dict[str, Any]:
    """Run a scene as ``shadefit run`` does and return what results.json holds: every
    effect's choices and errors (``effects``), the GPU check rows (``gate``), ``passed``
    and ``verdict``. ``scene`` is a scene file, its tables as Python values (what
    :func:`tomllib.loads` returns; docs/scenes.md), or None for the shipped default scene.

    Nothing is written unless ``out`` names a folder, which is then checked and written as
    ``shadefit run --out`` does (new, empty or an earlier run's; ``replace=True``
    replaces any folder). ``progress`` receives each step's description;
    ``studies=False`` leaves out what the choices and checks do not need, as
    ``shadefit run --no-studies``. A scene that
    breaches a budget returns with ``passed`` false; a bad scene raises
    :class:`shadefit.fresnel.DataError` naming the field; no GL raises
    :class:`shadefit.glrun.GLUnavailableError`.
    """
    loaded = reports.load_scene(scene)
    folder = None if out is None else Path(out)
    result = reports.run_scene(
        loaded,
        folder,
        API_COMMAND,
        _version(),
        progress,
        workers=reports.figure_workers(),
        replace=replace,
        studies=studies,
    )
    return result.results
