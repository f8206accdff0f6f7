"""The fitter of each Fresnel model: a :class:`~fits._targets.Target` and a method in,
the model's parameters (float64) and the record of how they were found out.

Per model (DESIGN.md "I."; the correction term's methods are :mod:`fits._fresnel_fits`):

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
    both with optimistix's Levenberg–Marquardt (JAX derivatives) in box coordinates
    ``log n, log k = lo + (hi − lo)·sigmoid(z)``, ``minimax`` by a compass search in
    ``(log n, log k)`` (derivative free, for the max norm). For a spectral target the
    measured ``(n, k)`` are the answer (closed form).

Every solver's outcome is recorded (:attr:`Fitted.solver`): where Levenberg–Marquardt
stops without converging (an unreachable target, such as an F0 above 1, runs into the
box), the best point it found is kept and a note says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from numpy.typing import NDArray

from shadefit.fresnel import (
    GULBRANDSEN_R_MAX,
    conductor_reflectance,
    f82_a,
    f82_tint,
    float64,
    gulbrandsen_to_nk,
    schlick,
)

from ._fresnel_fits import fit_corrections
from ._targets import Target

__all__ = [
    "CLOSED_FORM",
    "Fitted",
    "Fitter",
    "fit_exact_rgb",
    "fit_f82",
    "fit_gulbrandsen",
    "fit_lazanyi",
    "fit_lazanyi_int",
    "fit_schlick",
]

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
#: exact_rgb's Levenberg–Marquardt (optimistix): tolerances and step cap.
LM_RTOL = 1e-10
LM_ATOL = 1e-12
LM_MAX_STEPS = 256
#: Smallest ``k`` exact_rgb's search uses (``log k`` must be finite), and the box its
#: free searches stay in: n in [0.02, 100], k in [1e-6, 100] (a smaller n bends the curve
#: within 1e-6 of normal incidence, finer than any evaluation grid).
K_FLOOR = 1e-6
LOG_NK_LOW = np.log([0.02, K_FLOOR])
LOG_NK_HIGH = np.log([100.0, 100.0])
#: How far inside the box the sigmoid coordinates of a starting point are placed (a
#: start on the box's edge would be an infinite z).
BOX_MARGIN = 1e-9


@dataclass(frozen=True)
class Fitted:
    """What a fitter found: float64 parameters per channel and its record."""

    params: dict[str, FloatArray]
    method: str  # the method applied: the one asked for, or ``closed_form``
    derived: dict[str, FloatArray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    solver: str | None = None  # the iterative solver's outcome, where one ran


#: ``fitter(target, method) → Fitted``.
Fitter = Callable[[Target, str], Fitted]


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


_LOW = jnp.asarray(LOG_NK_LOW)
_SPAN = jnp.asarray(LOG_NK_HIGH - LOG_NK_LOW)


def _nk_residuals(z: jax.Array, args: tuple[jax.Array, ...]) -> jax.Array:
    """Weighted residuals of one channel at box coordinates ``z`` (2,)."""
    c, values, sqrt_w = args
    log_nk = _LOW + _SPAN * jax.nn.sigmoid(z)
    return sqrt_w * (conductor_reflectance(c, jnp.exp(log_nk[0]), jnp.exp(log_nk[1])) - values)


def _nk_solve(z0: jax.Array, c: jax.Array, values: jax.Array, sqrt_w: jax.Array) -> Any:
    solver: Any = optx.LevenbergMarquardt(rtol=LM_RTOL, atol=LM_ATOL)
    solution: Any = optx.least_squares(
        _nk_residuals, solver, z0, args=(c, values, sqrt_w), max_steps=LM_MAX_STEPS, throw=False
    )
    return solution.value, solution.result == optx.RESULTS.successful, solution.stats["num_steps"]


_nk_solve_jit = jax.jit(_nk_solve)


def _nk_polish(
    z0: jax.Array, c: jax.Array, values: jax.Array, sqrt_w: jax.Array
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """One Levenberg–Marquardt problem per channel (rows of ``z0``, columns of
    ``values``), compiled once per sample count. A loop, not ``vmap``: batching
    optimistix's while loop costs seconds of tracing for every new process."""
    solved = [_nk_solve_jit(z0[j], c, values[:, j], sqrt_w) for j in range(z0.shape[0])]
    return tuple(jnp.stack(parts) for parts in zip(*solved, strict=True))  # type: ignore[return-value]


def _levenberg_marquardt(
    t: Target, n: FloatArray, k: FloatArray
) -> tuple[FloatArray, FloatArray, str, list[str]]:
    """Weighted least squares of ``(n, k)`` per channel from the start ``(n, k)``; keeps the
    start where the solver ends worse (it cannot, unless it failed)."""
    start = np.clip(np.stack([np.log(n), np.log(k)], axis=1), LOG_NK_LOW, LOG_NK_HIGH)
    fraction = np.clip(
        (start - LOG_NK_LOW) / (LOG_NK_HIGH - LOG_NK_LOW), BOX_MARGIN, 1 - BOX_MARGIN
    )
    with float64():
        solved = _nk_polish(
            jnp.asarray(np.log(fraction / (1 - fraction)), dtype=jnp.float64),
            jnp.asarray(t.cos, dtype=jnp.float64),
            jnp.asarray(t.values, dtype=jnp.float64),
            jnp.asarray(np.sqrt(t.weights), dtype=jnp.float64),
        )
        z = np.asarray(solved[0], dtype=np.float64)
    converged = np.asarray(solved[1], dtype=bool)
    steps = np.asarray(solved[2])
    log_nk = LOG_NK_LOW + (LOG_NK_HIGH - LOG_NK_LOW) / (1 + np.exp(-z))
    solved_n, solved_k = np.exp(log_nk[:, 0]), np.exp(log_nk[:, 1])

    def cost(n_: FloatArray, k_: FloatArray) -> FloatArray:
        error = _fresnel(t.cos, n_[None], k_[None])[0] - t.values
        return np.asarray(t.weights @ (error * error))

    keep = np.isfinite(log_nk).all(axis=1) & (cost(solved_n, solved_k) <= cost(n, k))
    failed = [t.channels[j] for j in np.flatnonzero(~converged)]
    notes = []
    if failed:
        notes.append(
            f"Levenberg-Marquardt did not converge in channel(s) {', '.join(failed)} within "
            f"{LM_MAX_STEPS} steps (an unreachable target runs into the (n, k) box): the "
            "best point found is kept"
        )
    status = (
        f"optimistix LevenbergMarquardt: converged in {int(converged.sum())} of "
        f"{len(converged)} channels, {int(steps.max())} steps at most"
    )
    return np.where(keep, solved_n, n), np.where(keep, solved_k, k), status, notes


def fit_exact_rgb(t: Target, method: str) -> Fitted:
    if t.kind == "spectral":  # per wavelength: the measured constants are exact
        return Fitted(
            {"n": t.wavelength_n, "k": t.wavelength_k},
            CLOSED_FORM,
            notes=("per wavelength: the measured (n, k)",),
        )
    channels = t.values.shape[1]
    cost = _objective(t, method, _schlick_peak(t))
    r = np.clip(t.f0, 1e-9, GULBRANDSEN_R_MAX)

    def on_circle(x: FloatArray) -> FloatArray:
        n, k = _on_f0_circle(r[None], x)
        return cost(_fresnel(t.cos, n, k))

    n, k = _on_f0_circle(r, _nested_grid(on_circle, channels))
    k = np.maximum(k, K_FLOOR)
    solver: str | None = None
    notes: list[str] = []
    if method == "lsq":
        n, k, solver, notes = _levenberg_marquardt(t, n, k)
    elif method == "minimax":
        n, k = _pattern_search(cost, t, n, k)
    return Fitted({"n": n, "k": k}, method, notes=tuple(notes), solver=solver)


def fit_gulbrandsen(t: Target, method: str) -> Fitted:
    cost = _objective(t, method, _schlick_peak(t))
    r = np.clip(t.f0, 0.0, GULBRANDSEN_R_MAX)

    def at(g: FloatArray) -> FloatArray:
        n, k = (np.asarray(v) for v in gulbrandsen_to_nk(np.broadcast_to(r, g.shape), g))
        return cost(_fresnel(t.cos, n, k))

    g = _nested_grid(at, t.values.shape[1])
    clipped = [t.channels[j] for j in np.flatnonzero(t.f0 > GULBRANDSEN_R_MAX)]
    notes = (
        (
            f"F0 above {GULBRANDSEN_R_MAX} in channel(s) {', '.join(clipped)}: r clipped "
            "(Gulbrandsen's map needs r < 1)",
        )
        if clipped
        else ()
    )
    return Fitted({"r": r, "g": g}, method, notes=notes)


def fit_schlick(t: Target, method: str) -> Fitted:
    return Fitted({"f0": t.f0}, CLOSED_FORM)


def fit_f82(t: Target, method: str) -> Fitted:
    tint = np.asarray(f82_tint(t.f0, t.f82))
    notes = (
        ("F82 tint above 1: the exact curve lies above Schlick's at 82 degrees",)
        if np.any(tint > 1)
        else ()
    )
    return Fitted(
        {"f0": t.f0, "a": np.asarray(f82_a(t.f0, t.f82))},
        CLOSED_FORM,
        derived={"tint": tint},
        notes=notes,
    )


def _correction(integer: bool) -> Fitter:
    def fit(t: Target, method: str) -> Fitted:
        error = np.asarray(schlick(t.cos[:, None], t.f0)) - t.values
        fits = fit_corrections(t.cos, error, t.weights, method, t.weighting, integer=integer)
        params = {
            "f0": t.f0,
            "a": np.array([f.a for f in fits]),
            "alpha": np.array([f.alpha for f in fits]),
        }
        solvers = {f.solver for f in fits if f.solver}
        failed = [t.channels[j] for j, f in enumerate(fits) if f.solver_failed]
        notes = (
            (
                f"Levenberg-Marquardt did not converge in channel(s) {', '.join(failed)}: "
                "the best point of the alpha grid is kept",
            )
            if failed
            else ()
        )
        return Fitted(params, method, notes=notes, solver="; ".join(sorted(solvers)) or None)

    return fit


fit_lazanyi = _correction(integer=False)
fit_lazanyi_int = _correction(integer=True)
