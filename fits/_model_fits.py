"""Fitting every Fresnel model of :data:`fresnel.MODELS` to a metal's exact curves.

Per model (DESIGN.md "I."; the per-channel methods of :mod:`fits._fresnel_fits`):

``schlick``, ``f82``
    No free parameter: F0 is the exact value at ``c = 1``, F82's ``a`` meets the exact
    value at ``c = 1/7``. Recorded as method ``closed_form``.
``lazanyi``, ``lazanyi_int``
    F0 exact, ``a, α`` fitted to Schlick's error by the requested method (whole α for
    ``lazanyi_int``).
``gulbrandsen``
    ``r`` = F0 (clipped to ``[0, GULBRANDSEN_R_MAX]``: an RGB F0 above 1, as gold's red in
    sRGB, is out of its reach), ``g ∈ [0, 1]`` by a nested grid search of the method's
    objective. ``boundary`` matches the exact value where Schlick's error peaks.
``exact_rgb``
    ``(n, k)`` per channel. The search starts on the circle of ``(n, k)`` that reproduce
    F0 (a nested grid over ``log n``), which holds the boundary fit; ``lsq`` then frees
    both by Levenberg–Marquardt in ``(log n, log k)``, ``minimax`` by a compass search
    there (derivative free, for the max norm). For a spectral target the measured
    ``(n, k)`` are the answer (closed form).

Errors are measured with the parameters rounded to float32, as the shader gets them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from numpy.typing import NDArray

from fresnel import ColourSettings, Metal, conductor_reflectance, float64
from fresnel._errors import unknown_name
from fresnel._model_table import MODELS, model
from fresnel._models import GULBRANDSEN_R_MAX, f82_a, f82_tint, gulbrandsen_to_nk, schlick

from ._accuracy import FitErrors, fit_errors
from ._fresnel_fits import METHODS, fit_corrections
from ._targets import FIT_SAMPLES, Target, target

__all__ = ["CLOSED_FORM", "ModelFit", "fit_model", "fit_models"]

FloatArray = NDArray[np.float64]
CLOSED_FORM = "closed_form"

#: Nested grid of the one-parameter searches: points per level and levels (resolution
#: ``(1/(points − 1))·(2/(points − 1))^(levels − 1)`` of the range: 6e-5 here).
GRID_POINTS = 41
GRID_LEVELS = 3
#: Compass search of exact_rgb's minimax fit in ``(log n, log k)``: a square of
#: 3×3 points, half-width from 0.1 down to 1e-5, halved when the centre is best.
PATTERN_POINTS = 3
PATTERN_START = 0.1
PATTERN_SHRINK = 0.5
PATTERN_END = 1e-5
PATTERN_STEPS = 200
#: exact_rgb's least squares: forward-difference step in ``log n, log k``, initial
#: damping, iteration cap and the step size at which it stops.
LM_STEP = 1e-7
LM_DAMPING = 1e-3
LM_ITERATIONS = 40
LM_TOLERANCE = 1e-9
LM_DIAGONAL_FLOOR = 1e-20
LM_DAMPING_GIVE_UP = 1e8
#: Smallest ``k`` exact_rgb's search uses (``log k`` must be finite), and the box its
#: free searches stay in: n in [0.02, 100], k in [1e-6, 100] (a smaller n bends the curve
#: within 1e-6 of normal incidence, finer than any evaluation grid).
K_FLOOR = 1e-6
LOG_NK_LOW = np.log([0.02, K_FLOOR])
LOG_NK_HIGH = np.log([100.0, 100.0])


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
            "cost": vars(MODELS[self.model].cost) | {"weighted": MODELS[self.model].cost.weighted},
            "notes": list(self.notes),
        }


@jax.jit
def _fresnel_grid(c: jax.Array, n: jax.Array, k: jax.Array) -> jax.Array:
    """Exact Fresnel for candidates (P, C) at samples (N,): shape (P, N, C)."""
    return conductor_reflectance(c[None, :, None], n[:, None, :], k[:, None, :])


def _fresnel(c: FloatArray, n: FloatArray, k: FloatArray) -> FloatArray:
    with float64():
        return np.asarray(
            _fresnel_grid(
                jnp.asarray(c, dtype=jnp.float64),
                jnp.asarray(n, dtype=jnp.float64),
                jnp.asarray(k, dtype=jnp.float64),
            )
        )


def _objective(t: Target, method: str, peak: np.ndarray) -> Callable[[FloatArray], FloatArray]:
    """Cost of candidate curves (P, N, C) per candidate and channel: (P, C)."""
    channels = np.arange(t.values.shape[1])

    def cost(curves: FloatArray) -> FloatArray:
        error = curves - t.values[None]
        if method == "lsq":
            return np.einsum("n,pnc->pc", t.weights, error * error)
        if method == "minimax":
            return np.abs(error).max(axis=1)
        return np.abs(error[:, peak, channels])  # boundary: meet the curve at the peak

    return cost


def _nested_grid(
    cost: Callable[[FloatArray], FloatArray], channels: int, lo: float = 0.0, hi: float = 1.0
) -> FloatArray:
    """Per channel, the ``x ∈ [lo, hi]`` of least ``cost(x (P, C)) → (P, C)``."""
    low = np.full(channels, lo)
    high = np.full(channels, hi)
    index = np.arange(channels)
    best = low
    for _ in range(GRID_LEVELS):
        x = low + (high - low) * np.linspace(0, 1, GRID_POINTS)[:, None]
        best = x[np.argmin(cost(x), axis=0), index]
        step = (high - low) / (GRID_POINTS - 1)
        low, high = np.maximum(best - step, lo), np.minimum(best + step, hi)
    return best


def _schlick_peak(t: Target) -> np.ndarray:
    """Per channel, the sample (strictly inside (0, 1)) where Schlick's error peaks."""
    error = np.asarray(schlick(t.cos[:, None], t.f0)) - t.values
    inner = np.flatnonzero((t.cos > 0) & (t.cos < 1))
    return inner[np.argmax(np.abs(error[inner]), axis=0)]


def _on_f0_circle(r: FloatArray, x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The ``(n, k)`` with normal reflectance ``r`` at position ``x ∈ [0, 1]`` in ``log n``
    between ``(1 − √r)/(1 + √r)`` (``k = 0``; raised to the search box's smallest n) and
    ``(1 + √r)/(1 − √r)`` (``k = 0``)."""
    root = np.sqrt(r)
    log_lo, log_hi = np.log((1 - root) / (1 + root)), np.log((1 + root) / (1 - root))
    log_lo = np.minimum(np.maximum(log_lo, LOG_NK_LOW[0]), log_hi)  # inside the search box
    n = np.exp(log_lo + x * (log_hi - log_lo))
    k2 = (r * (n + 1) ** 2 - (n - 1) ** 2) / (1 - r)
    return n, np.sqrt(np.maximum(k2, 0))


def _pattern_search(
    cost: Callable[[FloatArray], FloatArray],
    t: Target,
    n: FloatArray,
    k: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Compass search in ``(log n, log k)``, per channel: move to the best point of a
    square around the centre, halve the square when the centre itself is best."""
    channels = len(n)
    u, v = np.log(n), np.log(k)
    offsets = np.linspace(-1, 1, PATTERN_POINTS)
    du, dv = (g.ravel()[:, None] for g in np.meshgrid(offsets, offsets, indexing="ij"))
    centre = int(np.flatnonzero((du[:, 0] == 0) & (dv[:, 0] == 0))[0])
    width = np.full(channels, PATTERN_START)
    index = np.arange(channels)
    for _ in range(PATTERN_STEPS):
        cu = np.clip(u[None] + width * du, LOG_NK_LOW[0], LOG_NK_HIGH[0])
        cv = np.clip(v[None] + width * dv, LOG_NK_LOW[1], LOG_NK_HIGH[1])
        choice = np.argmin(cost(_fresnel(t.cos, np.exp(cu), np.exp(cv))), axis=0)
        stay = choice == centre  # argmin picks the first of ties; the centre is not first
        u, v = cu[choice, index], cv[choice, index]
        width = np.where(stay, width * PATTERN_SHRINK, width)
        if np.all(width < PATTERN_END):
            break
    return np.exp(u), np.exp(v)


def _levenberg_marquardt(t: Target, n: FloatArray, k: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Weighted least squares in ``(log n, log k)``, per channel, by Levenberg–Marquardt
    with a forward-difference Jacobian (three curves per step, all channels at once)."""
    x = np.clip(np.stack([np.log(n), np.log(k)], axis=1), LOG_NK_LOW, LOG_NK_HIGH)  # (C, 2)
    sqrt_w = np.sqrt(t.weights)[:, None]
    offsets = np.array([[0.0, 0.0], [LM_STEP, 0.0], [0.0, LM_STEP]])

    def residuals(points: FloatArray) -> FloatArray:  # (P, C, 2) → (P, N, C)
        curves = _fresnel(t.cos, np.exp(points[..., 0]), np.exp(points[..., 1]))
        return sqrt_w * (curves - t.values[None])

    damping = np.full(len(n), LM_DAMPING)
    for _ in range(LM_ITERATIONS):
        r0, r_u, r_v = residuals(x[None] + offsets[:, None, :])
        jacobian = np.stack([(r_u - r0) / LM_STEP, (r_v - r0) / LM_STEP], axis=2)  # (N, C, 2)
        normal = np.einsum("nci,ncj->cij", jacobian, jacobian)
        gradient = np.einsum("nci,nc->ci", jacobian, r0)
        # Marquardt's scaling by the diagonal, floored so a flat direction stays solvable.
        diagonal = np.diagonal(normal, axis1=1, axis2=2) + LM_DIAGONAL_FLOOR
        scaled = normal + damping[:, None, None] * diagonal[:, :, None] * np.eye(2)
        step = -np.linalg.solve(scaled, gradient[..., None])[..., 0]
        trial = np.clip(x + step, LOG_NK_LOW, LOG_NK_HIGH)
        stuck = np.all(trial == x, axis=1)  # pinned to the box
        cost = (r0**2).sum(axis=0)
        trial_cost = (residuals(trial[None])[0] ** 2).sum(axis=0)
        better = trial_cost < cost
        x = np.where(better[:, None], trial, x)
        damping = np.where(better, damping / 3, damping * 4)
        # Done where the step is negligible or stopped paying (an unreachable target,
        # such as an F0 above 1, runs into the box instead of converging).
        settled = (np.abs(step).max(axis=1) < LM_TOLERANCE) | (
            better & (cost - trial_cost <= LM_TOLERANCE * cost)
        )
        if np.all(settled | stuck | (damping > LM_DAMPING_GIVE_UP)):
            break
    return np.exp(x[:, 0]), np.exp(x[:, 1])


def _fit_exact_rgb(t: Target, method: str, peak: np.ndarray) -> dict[str, FloatArray]:
    channels = t.values.shape[1]
    cost = _objective(t, method, peak)
    r = np.clip(t.f0, 1e-9, GULBRANDSEN_R_MAX)

    def on_circle(x: FloatArray) -> FloatArray:
        n, k = _on_f0_circle(r[None], x)
        return cost(_fresnel(t.cos, n, k))

    n, k = _on_f0_circle(r, _nested_grid(on_circle, channels))
    k = np.maximum(k, K_FLOOR)
    if method == "lsq":
        n, k = _levenberg_marquardt(t, n, k)
    elif method == "minimax":
        n, k = _pattern_search(cost, t, n, k)
    return {"n": n, "k": k}


def _fit_gulbrandsen(
    t: Target, method: str, peak: np.ndarray
) -> tuple[dict[str, FloatArray], list[str]]:
    cost = _objective(t, method, peak)
    r = np.clip(t.f0, 0.0, GULBRANDSEN_R_MAX)

    def at(g: FloatArray) -> FloatArray:
        n, k = (np.asarray(v) for v in gulbrandsen_to_nk(np.broadcast_to(r, g.shape), g))
        return cost(_fresnel(t.cos, n, k))

    g = _nested_grid(at, t.values.shape[1])
    notes = []
    clipped = [t.channels[j] for j in np.flatnonzero(t.f0 > GULBRANDSEN_R_MAX)]
    if clipped:
        notes.append(
            f"F0 above {GULBRANDSEN_R_MAX} in channel(s) {', '.join(clipped)}: r clipped "
            "(Gulbrandsen's map needs r < 1)"
        )
    return {"r": r, "g": g}, notes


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
    """Fit model ``name`` to the target ``t`` by ``method`` (see the module docstring)."""
    spec = model(name)
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    notes: list[str] = []
    derived: dict[str, FloatArray] = {}
    applied = method
    if name == "schlick":
        params, applied = {"f0": t.f0}, CLOSED_FORM
    elif name == "f82":
        a = np.asarray(f82_a(t.f0, t.f82))
        params, applied = {"f0": t.f0, "a": a}, CLOSED_FORM
        derived["tint"] = np.asarray(f82_tint(t.f0, t.f82))
        if np.any(derived["tint"] > 1):
            notes.append("F82 tint above 1: the exact curve lies above Schlick's at 82 degrees")
    elif name in ("lazanyi", "lazanyi_int"):
        error = np.asarray(schlick(t.cos[:, None], t.f0)) - t.values
        fits = fit_corrections(
            t.cos, error, t.weights, method, t.weighting, integer=name == "lazanyi_int"
        )
        params = {
            "f0": t.f0,
            "a": np.array([f.a for f in fits]),
            "alpha": np.array([f.alpha for f in fits]),
        }
    elif name == "gulbrandsen":
        params, notes = _fit_gulbrandsen(t, method, _schlick_peak(t))
    elif t.kind == "spectral":  # exact_rgb per wavelength: the measured constants
        raise AssertionError("handled by fit_models")  # pragma: no cover
    else:
        params = _fit_exact_rgb(t, method, _schlick_peak(t))
    params32 = _to_float32(params, spec.integer_parameters)
    with float64():
        approximation = np.asarray(spec.evaluate(t.eval_all, params32), dtype=np.float64)
    return ModelFit(
        metal=t.metal,
        model=name,
        method=applied,
        target=t.kind,
        weighting=t.weighting,
        channels=t.channels,
        params=params32,
        errors=fit_errors(t, approximation),
        derived={k: np.asarray(v, dtype=np.float64) for k, v in derived.items()},
        notes=tuple(notes),
    )


def _spectral_exact(t: Target, metal: Metal, settings: ColourSettings) -> ModelFit:
    sampled = metal.constants.resample(settings.grid)
    params32 = _to_float32({"n": sampled.n, "k": sampled.k}, frozenset())
    with float64():
        approximation = np.asarray(
            MODELS["exact_rgb"].evaluate(t.eval_all, params32), dtype=np.float64
        )
    return ModelFit(
        metal=t.metal,
        model="exact_rgb",
        method=CLOSED_FORM,
        target=t.kind,
        weighting=t.weighting,
        channels=t.channels,
        params=params32,
        errors=fit_errors(t, approximation),
        notes=("per wavelength: the measured (n, k)",),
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
    """Fit ``models`` (default: all, in :data:`fresnel.MODELS` order) to ``metal``."""
    names = list(MODELS) if models is None else list(models)
    for name in names:
        model(name)  # unknown names fail before any work
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    settings = settings or ColourSettings()
    t = target(metal, kind, settings, weighting, samples)
    return [
        _spectral_exact(t, metal, settings)
        if name == "exact_rgb" and kind == "spectral"
        else fit_model(t, name, method)
        for name in names
    ]
