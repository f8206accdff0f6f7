"""A bad scene or gate file is refused before any work: in a fresh interpreter, with an
empty cache, the refusal names the file, line and field and has not imported JAX,
colour-science, moderngl or matplotlib (issue 27). Every knob parser of every effect
answers bad strings with the grammar and the range, never a Python repr (issue 25)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from shadefit import clustering, reflect
from shadefit.data import read_text
from shadefit.fresnel import DataError
from shadefit.reports import load_scene
from shadefit.reports._vpl_scene import parse_mode

#: The modules a refusal must not have loaded.
HEAVY = ("jax", "colour", "moderngl", "matplotlib", "optimistix", "scipy")
REFUSE = """
import json, sys
from shadefit.cli import main
code = main(sys.argv[1:])
print(json.dumps([code, [m for m in {heavy!r} if m in sys.modules]]))
"""
SCENE = read_text("scene.toml")
CORNELL = read_text("cornell.toml")
GLASS = read_text("glass.toml")


def _edited(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


#: (file text, command, the message's pattern).
BAD_FILES = [
    (
        _edited(SCENE, 'metal = "Au"', 'metal = "Aux"'),
        "run",
        r"line \d+: `materials.gold.metal`: unknown metal 'Aux'; did you mean 'Au'",
    ),
    (
        _edited(SCENE, "[reflect]\n", '[reflect]\nmethods = ["classical", "robust:8"]\n'),
        "run",
        r"`reflect.methods.1`: 'robust:8': expected robust:STEPSxN",
    ),
    (
        _edited(SCENE, "[clustering]\n", "[clustering]\nsides = [4, 3]\n"),
        "run",
        r"`clustering.sides.1`: 3 clusters a side do not divide point 'centre'",
    ),
    (
        _edited(SCENE, 'illuminant = "D65"', 'illuminant = "D66"'),
        "run",
        r"`colour.illuminant`: unknown illuminant 'D66'; did you mean 'D65'",
    ),
    (
        _edited(CORNELL, '"ratio:6"', '"ratio:0"'),
        "run",
        r"`vpl.modes.2`: 'ratio:0': ratio takes a stride, ratio:K",
    ),
    (
        _edited(GLASS, 'glass = "SF11"', 'glass = "SF111"'),
        "run",
        r"`materials.flint.glass`: unknown glass 'SF111'",
    ),
    (
        _edited(GLASS, 'material = "flint"', 'material = "flit"'),
        "run",
        r"`refract.glasses.flint_cube.material`: no glass material 'flit'",
    ),
    (
        _edited(GLASS, "radius = 0.3 }", "radius = 30.0 }"),
        "run",
        r"`refract.glasses.lens_ball.sphere`: the glass must lie inside the room",
    ),
    (
        '[gate]\neffects = ["fresnel"]\n[fresnel]\nmetals = ["Ag", "Zz"]\n',
        "gate",
        r"`fresnel.metals.1`: unknown metal 'Zz'",
    ),
]


@pytest.mark.parametrize(("text", "command", "message"), BAD_FILES)
def test_a_bad_file_is_refused_before_the_heavy_stack_loads(
    text: str, command: str, message: str, tmp_path: Path
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    flag = [str(path)] if command == "run" else ["--budget", str(path)]
    env = {"SHADEFIT_CACHE_DIR": str(tmp_path / "fresh-cache"), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-c", REFUSE.format(heavy=HEAVY), command, *flag, "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env=env,
        cwd=tmp_path,
    )
    code, loaded = json.loads(done.stdout.strip().splitlines()[-1])
    assert code == 2, done.stderr
    assert re.search(message, done.stderr), done.stderr
    assert str(path) in done.stderr
    assert loaded == []  # nothing heavy was imported to refuse it
    assert list(tmp_path.iterdir()) == [path]  # nothing written, not even the cache


#: Strings a user might type for a knob: empty, a missing part, zero, negative, huge,
#: a float where a whole number belongs, non-ASCII digits, NaN and infinities.
SWEEP = (
    "",
    ":",
    "x",
    "0",
    "-1",
    "99999999999999",
    "1.5",
    "١",
    "nan",
    "inf",
    "1e999",
    "é",
    " 2",
)
#: What an error must not show: Python's reprs and conversion messages.
PYTHON_REPR = re.compile(
    r"invalid literal|could not convert|Method\(|Settings\(|Lobe\(|object at 0x|Traceback|"
    r"NoneType|\bint\(\)|\bfloat\(\)"
)


def _sweep(prefixes: tuple[str, ...]) -> list[str]:
    return [f"{p}{s}" for p in prefixes for s in SWEEP] + list(prefixes)


def _refused(parse: object, text: str) -> str | None:
    try:
        parse(text)  # type: ignore[operator]
    except ValueError as error:
        return str(error)
    return None


@pytest.mark.parametrize(
    ("parse", "prefixes", "grammar", "valid"),
    [
        (
            reflect.Method.parse,
            (
                "fixed_point:",
                "guarded:",
                "secant:",
                "robust:",
                "robust:8x",
                "robust:x2",
                "classical:",
            ),
            "a method is classical, box",
            {"fixed_point:0", "guarded:0", "secant:0"},
        ),
        (
            clustering.Lobe.parse,
            ("ggx:", "phong:", "diffuse:"),
            "a lobe is diffuse",
            {"phong:0", "phong:1.5"},
        ),
        (clustering.parse_knob, ("oriented:", "disc:", "fog:"), "a knob is VARIANT:M", set()),
        (parse_mode, ("skip:", "ratio:", "ward:"), "a mode is unoccluded", {"skip:0"}),
        (
            reflect.RefractMethod.parse,
            ("box/fixed_point:", "secant:2/robust:", "robust:8x2/", "classical/", "/"),
            "a method is classical, box",
            {"box/fixed_point:0"},
        ),
    ],
    ids=["reflect-method", "clustering-lobe", "clustering-knob", "vpl-mode", "refract-method"],
)
def test_every_knob_error_states_the_grammar(
    parse: object, prefixes: tuple[str, ...], grammar: str, valid: set[str]
) -> None:
    accepted = set()
    for text in _sweep(prefixes):
        message = _refused(parse, text)
        if message is None:
            accepted.add(text)
            continue
        assert not PYTHON_REPR.search(message), (text, message)
        bounds = ("GGX's alpha is in (0, 1]", "a Phong exponent is 0 to")
        assert grammar in message or any(b in message for b in bounds), (text, message)
    assert accepted == valid  # exactly the well-formed knobs within their ranges


def test_the_bare_names_of_counted_methods_are_refused() -> None:
    for bare in ("fixed_point", "guarded", "secant", "robust"):
        with pytest.raises(ValueError, match=f"give {bare}'s counts as {bare}:"):
            reflect.Method.parse(bare)
    assert reflect.Method.parse("fixed_point:64").iterations == 64
    with pytest.raises(ValueError, match=r"fixed_point:65: N is 0–64"):
        reflect.Method.parse("fixed_point:65")
    with pytest.raises(ValueError, match=r"robust:300x2: STEPS is 1–256 and N is 1–64"):
        reflect.Method.parse("robust:300x2")


def test_a_scene_of_bare_fixed_point_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(
        _edited(SCENE, "[reflect]\n", '[reflect]\nmethods = ["fixed_point", "secant"]\n'),
        encoding="utf-8",
    )
    with pytest.raises(DataError, match=r"`reflect.methods.0`: 'fixed_point': give"):
        load_scene(path)
