"""Fits of the Lazányi correction: global optimality, quality, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fresnel
from shadefit.fits import fit_correction, sample_cosines
from shadefit.fresnel import F82_COS, f82_a, schlick

#: Issue 3: the lsq fit's weighted squared error within 1 % (or 1e-5 absolute) of a dense
#: brute-force search over (a, α).
BRUTE_FORCE_RELATIVE = 0.01
BRUTE_FORCE_ABSOLUTE = 1e-5
#: Issue 3: lazanyi by lsq keeps the max abs RGB error at or below this for every metal.
LAZANYI_MAX_ERROR = 0.02
SAMPLES = 256


@pytest.fixture(scope="module")
def schlick_errors() -> dict[str, np.ndarray]:
    c, _ = sample_cosines(SAMPLES, "cos")
    out = {}
    for key in fresnel.registry():
        exact = fresnel.rgb_reflectance(fresnel.load_metal(key).constants, c)
        out[key] = np.asarray(schlick(c[:, None], exact[-1])) - exact  # c[-1] == 1
    return out


def brute_force_cost(c: np.ndarray, e: np.ndarray, w: np.ndarray) -> float:
    """Dense grid over both a and α, independent of the variable projection."""
    alphas = np.geomspace(0.25, 60, 600)
    g = c[None, :] * (1 - c[None, :]) ** alphas[:, None]
    span = np.abs(e).max() / np.maximum(g.max(axis=1), 1e-12)
    best = np.inf
    for scale in (1.0, 0.1):
        a = np.linspace(-2 * scale, 2 * scale, 401)[:, None, None] * span[None, :, None]
        residual = e[None, None, :] - a * g[None, :, :]
        best = min(best, float((w * residual**2).sum(axis=2).min()))
    return best


def test_sample_weights() -> None:
    for weighting in ("angle", "cos", "hemisphere"):
        c, w = sample_cosines(64, weighting)
        assert c[0] == 0.0 and c[-1] == 1.0 and np.all(np.diff(c) > 0)
        assert w.sum() == pytest.approx(1.0) and np.all(w >= 0)
    c, w = sample_cosines(65, "hemisphere")
    assert np.sum(w * c) == pytest.approx(2 / 3, abs=1e-4)  # ∫ 2c·c dc


@pytest.mark.parametrize("key", ["Au", "Al", "W"])
def test_lsq_is_global(key: str, schlick_errors: dict[str, np.ndarray]) -> None:
    c, w = sample_cosines(SAMPLES, "cos")
    for channel in range(3):
        e = schlick_errors[key][:, channel]
        fit = fit_correction(c, e, w, "lsq")
        ours = fit.objective**2
        reference = brute_force_cost(c, e, w)
        assert ours <= reference * (1 + BRUTE_FORCE_RELATIVE) + BRUTE_FORCE_ABSOLUTE**2, (
            key,
            channel,
        )


def test_quality_against_schlick_and_f82(schlick_errors: dict[str, np.ndarray]) -> None:
    c, w = sample_cosines(SAMPLES, "cos")
    for key, errors in schlick_errors.items():
        constants = fresnel.load_metal(key).constants
        f0 = fresnel.rgb_reflectance(constants, 1.0)
        at_82 = fresnel.rgb_reflectance(constants, F82_COS)
        a82 = np.asarray(f82_a(f0, at_82))
        for channel in range(3):
            e = errors[:, channel]
            fit = fit_correction(c, e, w, "lsq")
            lazanyi_error = np.abs(e - fit.a * c * (1 - c) ** fit.alpha).max()
            f82_error = np.abs(e - a82[channel] * c * (1 - c) ** 6).max()
            minimax = fit_correction(c, e, w, "minimax")
            minimax_error = np.abs(e - minimax.a * c * (1 - c) ** minimax.alpha).max()
            assert lazanyi_error <= LAZANYI_MAX_ERROR, (key, channel, lazanyi_error)
            assert lazanyi_error < np.abs(e).max(), (key, channel)
            assert lazanyi_error <= f82_error + 1e-9, (key, channel)
            assert minimax_error <= lazanyi_error + 1e-9, (key, channel)


def test_boundary_reading() -> None:
    """The boundary fit puts the correction's peak on Schlick's largest error, at its height."""
    c = np.linspace(0, 1, 1001)
    alpha_true, a_true = 4.0, 0.3
    e = a_true * c * (1 - c) ** alpha_true
    fit = fit_correction(c, e, np.full(c.shape, 1 / c.size), "boundary")
    assert fit.alpha == pytest.approx(alpha_true, rel=1e-2)
    assert fit.a == pytest.approx(a_true, rel=1e-2)


def test_fits_are_deterministic(schlick_errors: dict[str, np.ndarray]) -> None:
    c, w = sample_cosines(SAMPLES, "hemisphere")
    e = schlick_errors["Fe"][:, 1]
    for method in ("boundary", "lsq", "minimax"):
        assert fit_correction(c, e, w, method) == fit_correction(c, e, w, method)


def test_unknown_method_and_weighting() -> None:
    c, w = sample_cosines(16, "cos")
    with pytest.raises(KeyError, match=r"unknown fit method 'lsqr'.*did you mean 'lsq'"):
        fit_correction(c, c, w, "lsqr")
    with pytest.raises(KeyError, match=r"unknown weighting 'cosine'"):
        sample_cosines(16, "cosine")
