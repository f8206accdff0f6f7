"""Fitting the models of :data:`fits.MODELS` to a metal's exact curves: each model's
fitter (:mod:`fits._fitters`) finds float64 parameters; here they are rounded to float32,
as the shader gets them, and the errors are measured with those.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shadefit.data.memo import memoised
from shadefit.data.options import FIT_SAMPLES
from shadefit.fresnel import ColourSettings, Metal, float64, unknown_name

from ._accuracy import FitErrors, fit_errors
from ._fitters import CLOSED_FORM
from ._fresnel_fits import METHODS
from ._model_table import MODELS, model
from ._targets import Target, target

__all__ = ["CLOSED_FORM", "ModelFit", "fit_model", "fit_models"]

FloatArray = NDArray[np.float64]
#: The subpackages whose code computes a fit (for :func:`shadefit.data.memo.memoised`).
FIT_CODE = ("fits", "fresnel", "data")


@dataclass(frozen=True, eq=False)
class ModelFit:
    """One model fitted to one metal: its parameters (float32-exact), errors and record."""

    metal: str
    model: str
    method: str
    target: str
    weighting: str
    channels: tuple[str, ...]
    params: dict[str, np.ndarray]
    errors: FitErrors
    derived: dict[str, np.ndarray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    solver: str | None = None  # the iterative solver's outcome, where one ran

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready numbers (float32 parameters printed as their float64 value)."""
        return {
            "metal": self.metal,
            "model": self.model,
            "method": self.method,
            "target": self.target,
            "weighting": self.weighting,
            "channels": list(self.channels),
            "params": {k: v.tolist() for k, v in self.params.items()},
            "derived": {k: v.tolist() for k, v in self.derived.items()},
            "errors": self.errors.as_dict(),
            "notes": list(self.notes),
            "solver": self.solver,
        }


def _to_float32(params: dict[str, FloatArray], integer: frozenset[str]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, value in params.items():
        value = np.asarray(value, dtype=np.float64)
        if not np.all(np.isfinite(value)):
            raise ArithmeticError(f"fit produced a non-finite `{name}`: {value.tolist()}")
        if name in integer:
            out[name] = np.rint(value).astype(np.int64)
        else:
            out[name] = value.astype(np.float32).astype(np.float64)
    return out


def fit_model(t: Target, name: str, method: str = "lsq") -> ModelFit:
    """Fit model ``name`` to the target ``t`` by ``method`` (see :mod:`fits._fitters`)."""
    spec = model(name)
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    found = spec.fitter(t, method)
    params32 = _to_float32(found.params, spec.integer_parameters)
    with float64():
        approximation = np.asarray(spec.evaluate(t.eval_all, params32), dtype=np.float64)
    return ModelFit(
        metal=t.metal,
        model=name,
        method=found.method,
        target=t.kind,
        weighting=t.weighting,
        channels=t.channels,
        params=params32,
        errors=fit_errors(t, approximation),
        derived={k: np.asarray(v, dtype=np.float64) for k, v in found.derived.items()},
        notes=found.notes,
        solver=found.solver,
    )


def fit_models(
    metal: Metal,
    models: Sequence[str] | None = None,
    method: str = "lsq",
    kind: str = "rgb",
    settings: ColourSettings | None = None,
    weighting: str = "cos",
    samples: int = FIT_SAMPLES,
) -> list[ModelFit]:
    """Fit ``models`` (default: all, in :data:`fits.MODELS` order) to ``metal``; kept by
    :mod:`shadefit.data.memo` under what the fits read (the metal's constants, the
    models, method, target, colour settings, weighting and samples)."""
    names = list(MODELS) if models is None else list(models)
    for name in names:
        model(name)  # unknown names fail before any work
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    settings = settings or ColourSettings()
    key = (metal.label, metal.constants, tuple(names), method, kind, settings, weighting, samples)

    def compute() -> list[ModelFit]:
        t = target(metal, kind, settings, weighting, samples)
        return [fit_model(t, name, method) for name in names]

    return memoised("fits.fit_models", key, compute, code=FIT_CODE)
