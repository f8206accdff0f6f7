"""Fitting the Fresnel approximations of thesis result I to a metal's exact reflectance.

Targets are per RGB channel (the spectral reflectance projected at each angle) or per
wavelength. The Lazányi correction ``a·c·(1 − c)^α`` is fitted by one of three methods:

``boundary``
    The thesis' "simple boundary conditions", read as: the correction's peak, at
    ``c* = 1/(α + 1)`` (where ``d/dc [c (1 − c)^α] = 0``), sits on the cosine ``c_e`` where
    Schlick's error ``e(c) = Schlick(c) − F(c)`` is largest in magnitude, and its height
    equals that error. Hence ``α = 1/c_e − 1`` and ``a = e(c_e) / (c_e (1 − c_e)^α)``.
``lsq``
    Weighted least squares. ``a`` is linear given ``α``: ``a(α) = Σ w e g / Σ w g²`` with
    ``g = c (1 − c)^α`` (variable projection, Golub and Pereyra 1973,
    doi:10.1137/0710036); ``α`` is searched globally on a dense grid, then ``(a, α)`` is
    polished with optimistix's Levenberg–Marquardt.
``minimax``
    Minimise the largest absolute error, which is what budgets gate: for each ``α`` of a
    dense grid, the best ``a`` of the convex piecewise-linear ``max |e − a g|`` by golden
    section, then a finer grid around the best ``α``.

Weightings of the samples: ``angle`` (uniform in θ), ``cos`` (uniform in cos θ) and
``hemisphere`` (cosine-weighted solid angle, ``2 cos θ d(cos θ)``). Everything is in
float64 and deterministic: the same inputs give bit-identical numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from numpy.typing import NDArray

from fresnel import float64
from fresnel._errors import unknown_name

__all__ = [
    "ALPHA_RANGE",
    "METHODS",
    "WEIGHTINGS",
    "CorrectionFit",
    "fit_correction",
    "sample_cosines",
]

FloatArray = NDArray[np.float64]

METHODS = ("boundary", "lsq", "minimax")
WEIGHTINGS = ("angle", "cos", "hemisphere")

#: The α searched by ``lsq`` and ``minimax`` (the correction is negligible past 60).
ALPHA_RANGE = (0.25, 60.0)
#: Points of the global α grid (log-spaced).
ALPHA_GRID_POINTS = 1200
#: Points of minimax's coarse α grid (log-spaced), refined by 81 points around the best.
MINIMAX_GRID_POINTS = 160
#: Golden-section iterations for minimax's inner problem in ``a``.
GOLDEN_ITERATIONS = 60
#: Relative and absolute tolerances of the Levenberg–Marquardt polish.
LM_RTOL = 1e-12
LM_ATOL = 1e-14


def sample_cosines(count: int, weighting: str) -> tuple[FloatArray, FloatArray]:
    """``count`` sample cosines on [0, 1] (both ends included) and their weights.

    ``angle``: θ uniform on [0°, 90°]; ``cos``: cos θ uniform; ``hemisphere``: cos θ
    uniform with weight ``2 cos θ`` (cosine-weighted hemisphere). Weights sum to 1.
    """
    if weighting not in WEIGHTINGS:
        raise unknown_name("weighting", weighting, WEIGHTINGS)
    if count < 8:
        raise ValueError(f"`count` must be at least 8, got {count}")
    if weighting == "angle":
        theta = np.linspace(np.pi / 2, 0, count)  # increasing cos θ
        c = np.cos(theta)
        c[0] = 0.0  # cos(π/2) is 6e-17 in floating point
        w = np.ones(count)
    else:
        c = np.linspace(0, 1, count)
        w = 2 * c if weighting == "hemisphere" else np.ones(count)
    # Trapezoid weights in the sampled variable.
    w = w.copy()
    w[0] *= 0.5
    w[-1] *= 0.5
    return c, w / w.sum()


@dataclass(frozen=True)
class CorrectionFit:
    """``a`` and ``α`` of the Lazányi correction for one channel, with the fit's record."""

    a: float
    alpha: float
    method: str
    weighting: str
    objective: float  # weighted RMS (lsq, boundary) or max abs (minimax) error on the samples


def _basis(c: FloatArray, alpha: FloatArray) -> FloatArray:
    """``c (1 − c)^α`` for each α (rows) and c (columns); 0 at c = 1."""
    m = 1 - c
    with np.errstate(divide="ignore"):
        log_m = np.where(m > 0, np.log(np.where(m > 0, m, 1)), -np.inf)
    return c * np.exp(np.multiply.outer(alpha, log_m))


def _fit_boundary(c: FloatArray, error: FloatArray, w: FloatArray) -> tuple[float, float]:
    inner = (c > 0) & (c < 1)
    index = np.flatnonzero(inner)[np.argmax(np.abs(error[inner]))]
    ce = float(c[index])
    alpha = 1 / ce - 1
    a = float(error[index]) / (ce * (1 - ce) ** alpha)
    return a, alpha


def _lsq_profile(
    c: FloatArray, error: FloatArray, w: FloatArray, alphas: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Best ``a`` for each α (closed form) and the weighted squared error it leaves."""
    g = _basis(c, alphas)
    denominator = (w * g * g).sum(axis=1)
    a = np.where(denominator > 0, (w * error * g).sum(axis=1) / np.maximum(denominator, 1e-300), 0)
    residual = error[None, :] - a[:, None] * g
    return a, (w * residual * residual).sum(axis=1)


def _correction_residuals(params: jax.Array, args: tuple[jax.Array, ...]) -> jax.Array:
    c, error, sqrt_w = args
    a, log_alpha = params[0], params[1]
    m = 1 - c
    positive = m > 0
    power = jnp.where(positive, jnp.exp(jnp.exp(log_alpha) * jnp.log(jnp.where(positive, m, 1))), 0)
    return sqrt_w * (error - a * c * power)


@jax.jit
def _polish(start: jax.Array, args: tuple[jax.Array, ...]) -> jax.Array:
    """Levenberg–Marquardt on ``(a, log α)``, compiled once per sample count."""
    solver: Any = optx.LevenbergMarquardt(rtol=LM_RTOL, atol=LM_ATOL)
    solution: Any = optx.least_squares(
        _correction_residuals, solver, start, args=args, max_steps=256, throw=False
    )
    return solution.value


def _fit_lsq(c: FloatArray, error: FloatArray, w: FloatArray) -> tuple[float, float]:
    alphas = np.geomspace(*ALPHA_RANGE, ALPHA_GRID_POINTS)
    a_grid, cost = _lsq_profile(c, error, w, alphas)
    best = int(np.argmin(cost))
    with float64():
        args = tuple(jnp.asarray(v, dtype=jnp.float64) for v in (c, error, np.sqrt(w)))
        start = jnp.array([a_grid[best], np.log(alphas[best])], dtype=jnp.float64)
        solution = _polish(start, args)
        a, log_alpha = (float(v) for v in np.asarray(solution))
    alpha = float(np.exp(log_alpha))
    polished = _lsq_profile(c, error, w, np.array([alpha]))[1][0]
    inside = ALPHA_RANGE[0] <= alpha <= ALPHA_RANGE[1] * 2
    if not (np.isfinite(polished) and inside and polished <= cost[best]):
        return float(a_grid[best]), float(alphas[best])  # the polish did not improve
    return a, alpha


def _minimax_profile(
    c: FloatArray, error: FloatArray, alphas: FloatArray
) -> tuple[FloatArray, FloatArray]:
    g = _basis(c, alphas)
    bound = np.abs(error).max() / np.maximum(g.max(axis=1), 1e-300) * 4 + 1.0
    lo, hi = -bound, bound
    ratio = (np.sqrt(5) - 1) / 2

    def worst(a: FloatArray) -> FloatArray:
        return np.abs(error[None, :] - a[:, None] * g).max(axis=1)

    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = worst(x1), worst(x2)
    for _ in range(GOLDEN_ITERATIONS):
        left = f1 <= f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x2_new = np.where(left, x1, lo + ratio * (hi - lo))
        x1_new = np.where(left, hi - ratio * (hi - lo), x2)
        x1, x2 = x1_new, x2_new
        f1, f2 = worst(x1), worst(x2)
    a = (lo + hi) / 2
    return a, worst(a)


def _fit_minimax(c: FloatArray, error: FloatArray) -> tuple[float, float]:
    alphas = np.geomspace(*ALPHA_RANGE, MINIMAX_GRID_POINTS)
    a, cost = _minimax_profile(c, error, alphas)
    best = int(np.argmin(cost))
    lo, hi = alphas[max(best - 1, 0)], alphas[min(best + 1, len(alphas) - 1)]
    fine = np.linspace(lo, hi, 81)
    a_fine, cost_fine = _minimax_profile(c, error, fine)
    index = int(np.argmin(cost_fine))
    if cost_fine[index] <= cost[best]:
        return float(a_fine[index]), float(fine[index])
    return float(a[best]), float(alphas[best])


def fit_correction(
    c: FloatArray,
    schlick_error: FloatArray,
    weights: FloatArray,
    method: str = "lsq",
    weighting: str = "cos",
) -> CorrectionFit:
    """Fit ``a, α`` so that ``a·c·(1 − c)^α`` matches ``schlick_error = Schlick − exact``.

    ``c``, ``schlick_error`` and ``weights`` are 1-D arrays of one channel's samples
    (:func:`sample_cosines`). ``weighting`` is recorded, not applied: the weights are.
    """
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    c = np.asarray(c, dtype=np.float64)
    e = np.asarray(schlick_error, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if method == "boundary":
        a, alpha = _fit_boundary(c, e, w)
    elif method == "lsq":
        a, alpha = _fit_lsq(c, e, w)
    else:
        a, alpha = _fit_minimax(c, e)
    residual = e - a * _basis(c, np.array([alpha]))[0]
    objective = float(
        np.abs(residual).max() if method == "minimax" else np.sqrt((w * residual**2).sum())
    )
    return CorrectionFit(a=a, alpha=alpha, method=method, weighting=weighting, objective=objective)
