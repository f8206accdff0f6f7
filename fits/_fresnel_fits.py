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

import functools
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from numpy.typing import NDArray

from shadefit.data.options import FIT_METHODS
from shadefit.data.options import WEIGHTINGS as SAMPLE_WEIGHTINGS
from shadefit.fresnel import float64, unknown_name

__all__ = [
    "ALPHA_RANGE",
    "METHODS",
    "WEIGHTINGS",
    "CorrectionFit",
    "fit_correction",
    "fit_corrections",
    "sample_cosines",
]

FloatArray = NDArray[np.float64]

METHODS = FIT_METHODS
WEIGHTINGS = SAMPLE_WEIGHTINGS

#: The α searched by ``lsq`` and ``minimax`` (the correction is negligible past 60).
ALPHA_RANGE = (0.25, 60.0)
#: Points of the global α grid (log-spaced).
ALPHA_GRID_POINTS = 1200
#: The whole-number α of ``lazanyi_int`` (six bits; α = 0 would change F0).
INTEGER_ALPHAS = np.arange(1.0, 64.0)
#: Points of minimax's coarse α grid (log-spaced), refined by 81 points around the best.
MINIMAX_GRID_POINTS = 160
#: Golden-section iterations for minimax's inner problem in ``a``.
GOLDEN_ITERATIONS = 60
#: Relative and absolute tolerances of the Levenberg–Marquardt polish.
LM_RTOL = 1e-12
LM_ATOL = 1e-14
LM_MAX_STEPS = 256
#: How the polish is recorded in :attr:`CorrectionFit.solver`.
LM_SOLVER = "optimistix LevenbergMarquardt on (a, log alpha)"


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
    solver: str | None = None  # the polishing solver, where one ran
    solver_failed: bool = False  # it stopped without converging (the grid's best is kept)


def _basis(c: FloatArray, alpha: FloatArray) -> FloatArray:
    """``c (1 − c)^α`` for each α (rows) and c (columns); 0 at c = 1."""
    m = 1 - c
    with np.errstate(divide="ignore"):
        log_m = np.where(m > 0, np.log(np.where(m > 0, m, 1)), -np.inf)
    return c * np.exp(np.multiply.outer(alpha, log_m))


@functools.lru_cache(maxsize=8)
def _cached_basis(c_bytes: bytes, alpha_bytes: bytes) -> FloatArray:
    basis = _basis(np.frombuffer(c_bytes), np.frombuffer(alpha_bytes))
    basis.setflags(write=False)
    return basis


def _grid_basis(c: FloatArray, alphas: FloatArray) -> FloatArray:
    """:func:`_basis` on a grid of α, cached: every metal and channel shares it."""
    return _cached_basis(np.ascontiguousarray(c).tobytes(), np.ascontiguousarray(alphas).tobytes())


@functools.lru_cache(maxsize=8)
def _cached_weighted_basis(
    c_bytes: bytes, w_bytes: bytes, alpha_bytes: bytes
) -> tuple[FloatArray, FloatArray]:
    g = _cached_basis(c_bytes, alpha_bytes)
    gw = g * np.frombuffer(w_bytes)
    norm = (gw * g).sum(axis=1)[:, None]
    gw.setflags(write=False)
    norm.setflags(write=False)
    return gw, norm


def _fit_boundary(c: FloatArray, error: FloatArray, integer: bool) -> tuple[FloatArray, FloatArray]:
    inner = np.flatnonzero((c > 0) & (c < 1))
    index = inner[np.argmax(np.abs(error[inner]), axis=0)]  # per channel
    ce = c[index]
    alpha = 1 / ce - 1
    if integer:
        alpha = np.clip(np.round(alpha), 1, INTEGER_ALPHAS[-1])
    a = error[index, np.arange(error.shape[1])] / (ce * (1 - ce) ** alpha)
    return a, alpha


def _lsq_profile(
    c: FloatArray, error: FloatArray, w: FloatArray, alphas: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Best ``a`` for each α (rows) and channel (columns), in closed form, and the weighted
    squared error it leaves: ``Σ w e² − (Σ w e g)² / Σ w g²``."""
    gw, denominator = _cached_weighted_basis(
        np.ascontiguousarray(c).tobytes(),
        np.ascontiguousarray(w).tobytes(),
        np.ascontiguousarray(alphas).tobytes(),
    )
    numerator = gw @ error
    a = np.where(denominator > 0, numerator / np.maximum(denominator, 1e-300), 0.0)
    return a, (w @ (error * error))[None, :] - numerator * a


def _correction_residuals(params: jax.Array, args: tuple[jax.Array, ...]) -> jax.Array:
    c, error, sqrt_w = args
    a, log_alpha = params[0], params[1]
    m = 1 - c
    positive = m > 0
    power = jnp.where(positive, jnp.exp(jnp.exp(log_alpha) * jnp.log(jnp.where(positive, m, 1))), 0)
    return sqrt_w * (error - a * c * power)


def _polish_one(
    start: jax.Array, c: jax.Array, error: jax.Array, sqrt_w: jax.Array
) -> tuple[jax.Array, jax.Array]:
    solver: Any = optx.LevenbergMarquardt(rtol=LM_RTOL, atol=LM_ATOL)
    solution: Any = optx.least_squares(
        _correction_residuals,
        solver,
        start,
        args=(c, error, sqrt_w),
        max_steps=LM_MAX_STEPS,
        throw=False,
    )
    return solution.value, solution.result == optx.RESULTS.successful


#: Levenberg–Marquardt on ``(a, log α)``, one problem per channel (rows of ``start`` and
#: ``error``), compiled once per sample and channel count.
_polish_jit = jax.jit(_polish_one)


def _polish(
    start: jax.Array, c: jax.Array, error: jax.Array, sqrt_w: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """:func:`_polish_one` for each channel (rows); a loop, not ``vmap``, whose batching of
    optimistix's while loop costs seconds of tracing in every new process."""
    solved = [_polish_jit(start[j], c, error[j], sqrt_w) for j in range(start.shape[0])]
    return jnp.stack([v for v, _ in solved]), jnp.stack([ok for _, ok in solved])


def _fit_lsq(
    c: FloatArray, error: FloatArray, w: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``a``, ``α`` and whether the polish converged, per channel."""
    alphas = np.geomspace(*ALPHA_RANGE, ALPHA_GRID_POINTS)
    a_grid, cost = _lsq_profile(c, error, w, alphas)
    best = np.argmin(cost, axis=0)
    channels = np.arange(error.shape[1])
    a_start, alpha_start = a_grid[best, channels], alphas[best]
    with float64():
        solution, converged = _polish(
            jnp.asarray(np.stack([a_start, np.log(alpha_start)], axis=1), dtype=jnp.float64),
            jnp.asarray(c, dtype=jnp.float64),
            jnp.asarray(error.T, dtype=jnp.float64),
            jnp.asarray(np.sqrt(w), dtype=jnp.float64),
        )
        polished = np.asarray(solution, dtype=np.float64)
    a, alpha = polished[:, 0], np.exp(polished[:, 1])
    # Keep the polish only where it is finite, in range and no worse than the grid.
    residual = error.T - a[:, None] * _basis(c, np.where(np.isfinite(alpha), alpha, 1.0))
    polished_cost = (w * residual * residual).sum(axis=1)
    keep = (
        np.isfinite(polished_cost)
        & (alpha >= ALPHA_RANGE[0])
        & (alpha <= ALPHA_RANGE[1] * 2)
        & (polished_cost <= cost[best, channels])
    )
    return np.where(keep, a, a_start), np.where(keep, alpha, alpha_start), np.asarray(converged)


def _fit_lsq_integer(
    c: FloatArray, error: FloatArray, w: FloatArray
) -> tuple[FloatArray, FloatArray]:
    a_grid, cost = _lsq_profile(c, error, w, INTEGER_ALPHAS)
    best = np.argmin(cost, axis=0)
    return a_grid[best, np.arange(error.shape[1])], INTEGER_ALPHAS[best]


def _minimax_profile(
    c: FloatArray, error: FloatArray, alphas: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """For one channel's ``error``: the ``a`` minimising ``max |e − a g|`` for each α
    (convex in ``a``: golden section) and that maximum."""
    g = _grid_basis(c, alphas)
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


def _fit_minimax_channel(c: FloatArray, error: FloatArray, integer: bool) -> tuple[float, float]:
    if integer:
        a, cost = _minimax_profile(c, error, INTEGER_ALPHAS)
        best = int(np.argmin(cost))
        return float(a[best]), float(INTEGER_ALPHAS[best])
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


def fit_corrections(
    c: FloatArray,
    schlick_errors: FloatArray,
    weights: FloatArray,
    method: str = "lsq",
    weighting: str = "cos",
    *,
    integer: bool = False,
) -> tuple[CorrectionFit, ...]:
    """Fit ``a, α`` per channel so that ``a·c·(1 − c)^α`` matches ``Schlick − exact``.

    ``c`` and ``weights`` are 1-D (:func:`sample_cosines`); ``schlick_errors`` is
    ``(len(c), channels)``. ``integer=True`` restricts α to the whole numbers 1–63
    (``lazanyi_int``; α = 0 would move F0). ``weighting`` is recorded, not applied: the
    weights are.
    """
    if method not in METHODS:
        raise unknown_name("fit method", method, METHODS)
    c = np.ascontiguousarray(c, dtype=np.float64)
    e = np.asarray(schlick_errors, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if e.ndim != 2 or e.shape[0] != c.shape[0] or w.shape != c.shape:
        raise ValueError(
            f"`schlick_errors` must be (samples, channels) = ({c.shape[0]}, C) and `weights` "
            f"({c.shape[0]},); got {e.shape} and {w.shape}"
        )
    solver, converged = None, np.ones(e.shape[1], dtype=bool)
    if method == "boundary":
        a, alpha = _fit_boundary(c, e, integer)
    elif method == "lsq" and integer:
        a, alpha = _fit_lsq_integer(c, e, w)
    elif method == "lsq":
        a, alpha, converged = _fit_lsq(c, e, w)
        solver = LM_SOLVER
    else:
        pairs = [_fit_minimax_channel(c, e[:, j], integer) for j in range(e.shape[1])]
        a, alpha = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    fits = []
    for j in range(e.shape[1]):
        residual = e[:, j] - a[j] * _basis(c, np.array([alpha[j]]))[0]
        objective = float(
            np.abs(residual).max() if method == "minimax" else np.sqrt((w * residual**2).sum())
        )
        fits.append(
            CorrectionFit(
                float(a[j]),
                float(alpha[j]),
                method,
                weighting,
                objective,
                solver,
                not bool(converged[j]),
            )
        )
    return tuple(fits)


def fit_correction(
    c: FloatArray,
    schlick_error: FloatArray,
    weights: FloatArray,
    method: str = "lsq",
    weighting: str = "cos",
) -> CorrectionFit:
    """:func:`fit_corrections` for one channel: ``schlick_error`` is 1-D."""
    error = np.asarray(schlick_error, dtype=np.float64)
    return fit_corrections(c, error[:, None], weights, method, weighting)[0]
