"""Fits of every model to every registered metal: quality, global optimality, records."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fits, fresnel
from shadefit.fits import ModelFit

#: Issue 3: lazanyi by lsq keeps the max abs RGB error at or below this for every metal.
LAZANYI_MAX_ERROR = 0.02
#: A fit is "global" when its objective is within 1 % (or this, absolute) of brute force.
BRUTE_FORCE_RELATIVE = 0.01
BRUTE_FORCE_ABSOLUTE = 1e-5
#: Float32 rounding of the parameters moves a reported error by about this much.
FLOAT32_SLACK = 1e-6
#: How far the true maximum may lie above the maximum over the 2 x 2049-point evaluation
#: grids: about 1e-8 mid-range, up to 2e-7 near grazing, where the error bends sharply.
GRID_SLACK = 1e-6


@pytest.fixture(scope="module")
def all_fits() -> dict[tuple[str, str], dict[str, ModelFit]]:
    out = {}
    for key in fresnel.registry():
        metal = fresnel.load_metal(key)
        for method in ("lsq", "minimax"):
            out[(key, method)] = {f.model: f for f in fits.fit_models(metal, method=method)}
    return out


@pytest.mark.parametrize("key", list(fresnel.registry()))
def test_quality_per_issue(key: str, all_fits: dict) -> None:
    lsq, minimax = all_fits[(key, "lsq")], all_fits[(key, "minimax")]
    worst = {name: fit.errors.worst for name, fit in lsq.items()}
    assert worst["lazanyi"] <= LAZANYI_MAX_ERROR
    assert worst["lazanyi"] < worst["schlick"]
    assert worst["lazanyi"] <= worst["f82"] + FLOAT32_SLACK
    assert minimax["lazanyi"].errors.worst <= worst["lazanyi"] + FLOAT32_SLACK
    assert minimax["lazanyi_int"].errors.worst <= worst["lazanyi_int"] + FLOAT32_SLACK
    for fit in lsq.values():
        assert np.all(np.isfinite(fit.errors.max_abs)) and fit.errors.delta_e_max >= 0
        assert fit.method == ("closed_form" if fit.model in ("schlick", "f82") else "lsq")


def _independent_curve(fit: ModelFit, c: np.ndarray) -> np.ndarray:
    """The model evaluated with NumPy from its published formula, not through JAX."""
    p = fit.params
    m = (1 - c)[:, None]
    schlick = p.get("f0", 0) + (1 - p.get("f0", 0)) * m**5
    if fit.model == "schlick":
        return schlick
    if fit.model == "f82":
        return schlick - p["a"] * c[:, None] * m**6
    if fit.model in ("lazanyi", "lazanyi_int"):
        return schlick - p["a"] * c[:, None] * m ** p["alpha"].astype(float)
    if fit.model == "gulbrandsen":
        r, g = p["r"], p["g"]
        n = g * (1 - r) / (1 + r) + (1 - g) * (1 + np.sqrt(r)) / (1 - np.sqrt(r))
        k = np.sqrt(np.maximum((r * (n + 1) ** 2 - (n - 1) ** 2) / (1 - r), 0))
    else:
        n, k = p["n"], p["k"]
    # Complex-amplitude Fresnel (Born & Wolf §1.5), independent of the real-arithmetic form.
    eta = n + 1j * k
    cos_t = np.sqrt(1 - (1 - c[:, None] ** 2) / eta**2 + 0j)
    rs = (c[:, None] - eta * cos_t) / (c[:, None] + eta * cos_t)
    rp = (eta * c[:, None] - cos_t) / (eta * c[:, None] + cos_t)
    return (np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2


@pytest.mark.parametrize("key", ["Au", "Cr", "W"])
def test_reported_errors_reproduce_independently(key: str, all_fits: dict) -> None:
    metal = fresnel.load_metal(key)
    theta = np.linspace(0, np.pi / 2, 3001)
    c = np.clip(np.cos(theta), 0, 1)
    exact = fresnel.rgb_reflectance(metal.constants, c)
    for fit in all_fits[(key, "lsq")].values():
        measured = np.abs(_independent_curve(fit, c) - exact).max(axis=0)
        # Another grid finds the reported max (to the grids' resolution), and no more.
        assert np.all(measured <= fit.errors.max_abs + GRID_SLACK), fit.model
        assert np.all(measured >= fit.errors.max_abs * 0.97 - 1e-6), fit.model


def _lsq_costs(t: fits.Target, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The lsq objective of exact Fresnel at every (log n, log k) pair, per channel:
    ``(pairs, channels)`` (the curves are the channels' common part)."""
    curves = np.asarray(
        fresnel.conductor_reflectance(t.cos[None, :], np.exp(u)[:, None], np.exp(v)[:, None])
    )
    return np.stack(
        [((curves - t.values[None, :, c]) ** 2 * t.weights).sum(axis=1) for c in range(3)], 1
    )


def _brute_exact_rgb(t: fits.Target) -> list[float]:
    """Per channel, the lsq objective's least value on a dense (log n, log k) grid and a
    finer one around its best."""
    u, v = (
        g.ravel()
        for g in np.meshgrid(
            np.linspace(np.log(1e-3), np.log(20), 161),
            np.linspace(np.log(1e-2), np.log(20), 161),
            indexing="ij",
        )
    )
    coarse = _lsq_costs(t, u, v)  # one grid for all three channels
    best = []
    for channel in range(3):
        index = int(np.argmin(coarse[:, channel]))
        span = 0.06
        uu, vv = (
            g.ravel()
            for g in np.meshgrid(
                np.linspace(u[index] - span, u[index] + span, 61),
                np.linspace(v[index] - span, v[index] + span, 61),
                indexing="ij",
            )
        )
        fine = _lsq_costs(t, uu, vv)[:, channel]
        best.append(float(min(coarse[index, channel], fine.min())))
    return best


@pytest.mark.parametrize("key", ["Ag", "Fe", "W"])
def test_exact_rgb_lsq_is_global(key: str) -> None:
    t = fits.target(fresnel.load_metal(key))
    fit = fits.fit_model(t, "exact_rgb", "lsq")
    brute = _brute_exact_rgb(t)
    for channel in range(3):
        n, k = fit.params["n"][channel], fit.params["k"][channel]
        curve = np.asarray(fresnel.conductor_reflectance(t.cos, n, k))
        ours = float((t.weights * (curve - t.values[:, channel]) ** 2).sum())
        assert ours <= brute[channel] * (1 + BRUTE_FORCE_RELATIVE) + BRUTE_FORCE_ABSOLUTE**2


@pytest.mark.parametrize("key", ["Au", "Ni"])
def test_gulbrandsen_and_integer_fits_are_global(key: str) -> None:
    t = fits.target(fresnel.load_metal(key))
    g_fit = fits.fit_model(t, "gulbrandsen", "lsq")
    int_fit = fits.fit_model(t, "lazanyi_int", "lsq")
    g = np.linspace(0, 1, 4001)
    r = g_fit.params["r"]
    for channel in range(3):
        n, k = (np.asarray(v) for v in fresnel.gulbrandsen_to_nk(r[channel], g))
        curves = np.asarray(fresnel.conductor_reflectance(t.cos[None], n[:, None], k[:, None]))
        brute = ((curves - t.values[None, :, channel]) ** 2 * t.weights).sum(axis=1).min()
        ours_n, ours_k = fresnel.gulbrandsen_to_nk(r[channel], g_fit.params["g"][channel])
        ours_curve = np.asarray(fresnel.conductor_reflectance(t.cos, ours_n, ours_k))
        ours = (t.weights * (ours_curve - t.values[:, channel]) ** 2).sum()
        assert ours <= brute * (1 + BRUTE_FORCE_RELATIVE) + BRUTE_FORCE_ABSOLUTE**2
        # Whole α: try every one, with a by closed form.
        e = np.asarray(fresnel.schlick(t.cos, t.f0[channel])) - t.values[:, channel]
        costs = []
        for alpha in range(1, 64):
            basis = t.cos * (1 - t.cos) ** alpha
            a = (t.weights * e * basis).sum() / (t.weights * basis * basis).sum()
            costs.append((t.weights * (e - a * basis) ** 2).sum())
        assert int_fit.params["alpha"][channel] == 1 + int(np.argmin(costs))


def test_fits_are_deterministic() -> None:
    metal = fresnel.load_metal("Cu")
    first = fits.fit_models(metal, method="lsq")
    second = fits.fit_models(metal, method="lsq")
    for a, b in zip(first, second, strict=True):
        assert a.as_dict() == b.as_dict()


def test_parameters_are_float32_exact() -> None:
    for fit in fits.fit_models(fresnel.load_metal("Al")):
        for name, value in fit.params.items():
            if value.dtype.kind == "f":
                np.testing.assert_array_equal(value.astype(np.float32).astype(np.float64), value)
            else:
                assert value.dtype == np.int64, name


def test_spectral_target() -> None:
    metal = fresnel.load_metal("Cu")
    results = {
        f.model: f for f in fits.fit_models(metal, ["lazanyi", "exact_rgb"], kind="spectral")
    }
    lazanyi, exact = results["lazanyi"], results["exact_rgb"]
    assert len(lazanyi.channels) == len(fresnel.WavelengthGrid().wavelengths_nm) == 81
    assert lazanyi.params["alpha"].shape == (81,)
    assert exact.method == "closed_form" and exact.errors.worst < 1e-6
    assert exact.errors.delta_e_max < 1e-3
    assert 0 < lazanyi.errors.worst < 0.05


def test_weighting_is_recorded_and_changes_the_fit() -> None:
    metal = fresnel.load_metal("Fe")
    by_weighting = {w: fits.fit_models(metal, ["lazanyi"], weighting=w)[0] for w in fits.WEIGHTINGS}
    assert {f.weighting for f in by_weighting.values()} == set(fits.WEIGHTINGS)
    alphas = {w: tuple(f.params["alpha"]) for w, f in by_weighting.items()}
    assert len(set(alphas.values())) == 3


def test_boundary_fits() -> None:
    t = fits.target(fresnel.load_metal("Ni"))
    for name in ("lazanyi", "gulbrandsen", "exact_rgb"):
        fit = fits.fit_model(t, name, "boundary")
        assert fit.method == "boundary" and fit.errors.worst < 0.05


def test_bad_requests() -> None:
    metal = fresnel.load_metal("Au")
    with pytest.raises(KeyError, match="unknown model 'lazany'"):
        fits.fit_models(metal, ["lazany"])
    with pytest.raises(KeyError, match="unknown fit method 'lsqr'"):
        fits.fit_models(metal, ["lazanyi"], method="lsqr")
    with pytest.raises(KeyError, match="unknown fit target 'xyz'"):
        fits.target(metal, "xyz")


def test_gulbrandsen_notes_out_of_reach_f0() -> None:
    fit = fits.fit_models(fresnel.load_metal("Au"), ["gulbrandsen"])[0]
    assert fit.params["r"][0] == np.float32(fresnel.GULBRANDSEN_R_MAX)
    assert any("r clipped" in note for note in fit.notes)


def test_spectral_exact_rgb_through_the_public_fit_model() -> None:
    """Issue 10: this raised AssertionError ("handled by fit_models")."""
    metal = fresnel.load_metal("Au")
    t = fits.target(metal, "spectral")
    fit = fits.fit_model(t, "exact_rgb")
    sampled = metal.constants.resample(fresnel.ColourSettings().grid)
    assert fit.method == fits.CLOSED_FORM and len(fit.channels) == len(sampled.n)
    assert np.array_equal(fit.params["n"], np.float32(sampled.n).astype(np.float64))
    assert fit.errors.worst < 1e-6  # float32 rounding of the measured n, k only


def test_the_solver_outcome_is_recorded() -> None:
    """Gold's red F0 lies above 1 in linear sRGB: no (n, k) reaches it, the solver runs
    into the box and does not converge there; silver converges in every channel."""
    gold = fits.fit_models(fresnel.load_metal("Au"), ["exact_rgb", "lazanyi"])
    assert "converged in 2 of 3 channels" in str(gold[0].solver)
    assert any("did not converge in channel(s) r" in note for note in gold[0].notes)
    silver = fits.fit_models(fresnel.load_metal("Ag"), ["exact_rgb"])[0]
    assert "converged in 3 of 3 channels" in str(silver.solver) and not silver.notes
    assert str(gold[1].solver).startswith("optimistix LevenbergMarquardt")
    assert fits.fit_models(fresnel.load_metal("Ag"), ["schlick"])[0].solver is None
