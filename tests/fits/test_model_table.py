"""The model table: one complete record per model, measured static costs, the GLSL twins."""

from __future__ import annotations

import re
from importlib import resources

import numpy as np
import pytest

from shadefit import fits, fresnel
from shadefit.glrun import validate_glsl

C = np.linspace(0, 1, 101)


def test_dispatcher_rejects_unknown_names_with_the_valid_ones() -> None:
    assert fits.model("lazanyi").parameters == ("f0", "a", "alpha")
    with pytest.raises(KeyError, match=r"unknown model 'schlik'; did you mean 'schlick'.*valid:"):
        fits.model("schlik")


@pytest.mark.parametrize("name", list(fits.MODELS))
def test_every_record_is_complete(name: str) -> None:
    spec = fits.MODELS[name]
    assert spec.name == name
    assert set(spec.constants) == set(spec.parameters)
    assert all(re.fullmatch(r"[A-Z][A-Z0-9_]*", c) for c in spec.constants.values())
    assert spec.integer_parameters <= set(spec.parameters)
    assert re.fullmatch(r"#[0-9a-f]{6}", spec.colour)
    assert callable(spec.fitter) and callable(spec.function)
    folder = resources.files("shadefit.fresnel").joinpath("glsl")
    assert folder.joinpath(f"{spec.glsl_function}.glsl").is_file()


def test_the_shared_name_lists_are_the_table_s() -> None:
    from shadefit.data import options

    assert options.MODEL_NAMES == tuple(fits.MODELS)
    assert options.FIT_METHODS == fits.METHODS and options.WEIGHTINGS == fits.WEIGHTINGS
    assert options.GLSL_VERSIONS == tuple(fits.GLSL_TARGETS)
    assert options.COLOUR_SPACE_NAMES == tuple(fresnel.COLOUR_SPACES)
    assert options.OBSERVER_NAMES == tuple(fresnel.OBSERVERS)


def test_records_do_not_share_colours_or_functions() -> None:
    colours = [m.colour for m in fits.MODELS.values()]
    functions = [m.glsl_function for m in fits.MODELS.values()]
    assert len(set(colours)) == len(colours) and len(set(functions)) == len(functions)


def test_measured_static_costs_rank_the_models(glslang: None) -> None:
    """SPIR-V after spirv-opt -O, every parameter a uniform: the ranking the hand counts
    used to claim, now measured."""
    cost = {name: fits.model_cost(name) for name in fits.MODELS}
    weighted = {name: c.weighted for name, c in cost.items()}
    assert weighted["schlick"] < weighted["f82"] < weighted["lazanyi"] < weighted["exact_rgb"]
    assert weighted["exact_rgb"] < weighted["gulbrandsen"]
    assert cost["lazanyi_int"].transcendental == 0  # binary powers, no exp2/log2
    assert cost["lazanyi"].transcendental > 0
    assert cost["schlick"].division == 0 and cost["exact_rgb"].division > 0


@pytest.mark.parametrize("name", list(fits.MODELS))
def test_every_model_evaluates_per_channel(name: str) -> None:
    spec = fits.MODELS[name]
    params = {
        "f0": np.array([0.95, 0.8, 0.4]),
        "a": np.array([0.1, 0.05, 0.3]),
        "alpha": np.array([4, 9, 12])
        if "alpha" in spec.integer_parameters
        else np.array([4.0, 9.5, 12.0]),
        "r": np.array([0.95, 0.8, 0.4]),
        "g": np.array([0.9, 0.5, 0.2]),
        "n": np.array([0.2, 0.5, 1.4]),
        "k": np.array([3.5, 2.5, 1.9]),
    }
    with pytest.raises(ValueError, match="needs parameter"):
        spec.evaluate(C, {})
    values = np.asarray(spec.evaluate(C, params))
    assert values.shape == (101, 3) and np.all(np.isfinite(values))
    assert np.all(values >= -1e-6) and np.all(values <= 1 + 1e-6)


@pytest.mark.parametrize(
    "header", ["#version 330 core", "#version 300 es\nprecision highp float;\nprecision highp int;"]
)
def test_glsl_twins_compile(header: str, glslang: None) -> None:
    functions = [m.glsl_function for m in fits.MODELS.values()]
    validate_glsl(f"{header}\n{fresnel.glsl_source(functions)}", "frag", name="models")
