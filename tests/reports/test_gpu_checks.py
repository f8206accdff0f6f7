"""Issue 4: every model for every registered metal, emitted through the real GLSL path,
run on the GPU: parity with the float64 JAX model, the fit's error reproduced, extremes."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import fits, fresnel, glrun, reports

pytestmark = pytest.mark.gl

#: Issue 4: float32 exact Fresnel in GLSL against the float64 reference, for n in
#: [0.02, 10] and k in {0} ∪ [1e-4, 60]. Measured on llvmpipe: 5.4e-6 (near a critical
#: angle, where t0 = n² − k² − sin²θ cancels; the JAX float32 path compensates, GLSL does
#: not); median 3e-8.
EXACT_GLSL_FLOAT32_BOUND = 1e-5
PROVENANCE = fits.Provenance("test", fresnel.ColourSettings(), "lsq", "cos", 512, "test")


@pytest.fixture(scope="module")
def fitted() -> list[fits.FittedMetal]:
    out = []
    for key in fresnel.registry():
        metal = fresnel.load_metal(key)
        out.append(fits.FittedMetal(metal, tuple(fits.fit_models(metal))))
    return out


def test_the_cosines_hold_the_ends() -> None:
    c = reports.gpu_cosines()
    assert c.dtype == np.float32 and len(c) >= 4096 and np.all(np.diff(c) > 0)
    tiny = np.finfo(np.float32)
    for value in (0.0, 1.0, tiny.smallest_subnormal, tiny.smallest_normal):
        assert np.float32(value) in c
    assert np.nextafter(np.float32(1), np.float32(0)) in c


@pytest.mark.parametrize("target", list(fits.GLSL_TARGETS))
def test_every_model_and_metal_on_the_gpu(target: str, fitted: list) -> None:
    library = fits.emit_glsl(fitted, PROVENANCE, target)
    assert library.startswith(fits.GLSL_TARGETS[target])
    checks = reports.run_gpu_checks(fitted, library, PROVENANCE.settings)
    assert len(checks) == len(fresnel.registry()) * len(fits.MODELS)
    for check in checks:
        where = f"{check.metal} {check.model} ({target})"
        assert check.finite, where
        assert check.parity_max_abs <= reports.PARITY_TOLERANCE, where
        assert check.reproduces, (where, check.max_abs, check.reported_max_abs)


def test_exact_model_at_the_extremes() -> None:
    rng = np.random.default_rng(1)
    count = 100_000
    n = np.exp(rng.uniform(np.log(0.02), np.log(10), count)).astype(np.float32)
    k = np.exp(rng.uniform(np.log(1e-4), np.log(60), count))
    k = np.where(rng.random(count) < 0.1, 0.0, k).astype(np.float32)
    c = rng.random(count).astype(np.float32)
    c[:200] = 0.0
    c[200:400] = 1.0
    n[400:600], k[400:600] = 10.0, 60.0
    library = "#version 330 core\n" + fresnel.glsl_source(["sf_exact_rgb"])
    gpu = glrun.evaluate(
        library, {"f": "sf_exact_rgb(c, vec3(n), vec3(k))"}, {"c": c, "n": n, "k": k}
    )
    reference = np.asarray(
        fresnel.conductor_reflectance(c.astype(float), n.astype(float), k.astype(float))
    )
    values = gpu["f"][:, 0].astype(np.float64)
    assert np.all(np.isfinite(values)) and np.all((values >= 0) & (values <= 1 + 1e-6))
    assert np.max(np.abs(values - reference)) <= EXACT_GLSL_FLOAT32_BOUND
