"""Theses II and III in HLSL, Metal and WGSL: the native twins of the reflect and
clustering libraries, run through :func:`glrun.run_samples` with the same textures, against
the JAX mirrors in float64 (independent of every shader) and against the GLSL on the GPU;
the texture plumbing of each language checked on texels of known value; every GLSL
function has its three twins; names from a scene reach only identifiers and escaped
comments in every language."""

from __future__ import annotations

import importlib
import re
from importlib import resources

import numpy as np
import pytest

from shadefit import clustering, fits, fresnel, geometry, glrun, reflect
from shadefit.fresnel import ColourSettings

from ..clustering import WALLS
from ..conftest import require_target, require_tool

TARGETS = ["hlsl", "msl", "wgsl"]
# The room of the GLSL twins' own test against the JAX mirror (tests/reflect).
LOW = np.array([-2.5, 0.0, -2.25])
HIGH = np.array([2.5, 3.0, 2.25])
ORIGIN = np.array([0.3, 1.2, -0.4])
KNOBS = ("classical", "box", "fixed_point:2", "secant:2", "robust:8x2")
#: float32 shading against the float64 sums on the same clusters (the GLSL's own test).
SHADING = 1e-4
#: float32 reduction of up to 8² texels against float64 (the GLSL's own test).
REDUCTION = 1e-3


def _tools(target: str) -> None:
    require_target(fits.target_language(target)[0].name)


def _files(parts: list, targets: list[str]) -> dict[str, str]:
    return {
        t: fits.assemble_shader(
            [p(t) for p in parts], version="t", command="t", settings=ColourSettings(), target=t
        )
        for t in ["glsl330", *targets]
    }


@pytest.fixture(scope="module")
def room() -> tuple[reflect.CubeMap, reflect.Samples, list[fits.FittedMetal], fits.Provenance]:
    colours = ((0.9, 0.6, 0.3), (0.1, 0.2, 0.4))
    wall = geometry.Surface("w", "emitter", geometry.Pattern("checker", colours, size=0.25))
    scene = geometry.SceneGeometry(tuple(LOW), tuple(HIGH), ("w",) * 6, {"w": wall}).compile()  # type: ignore[arg-type]
    views = geometry.ViewSet("cube:o", tuple(geometry.cube_views(tuple(ORIGIN), 32)), scene)  # type: ignore[arg-type]
    cube = reflect.cube_map(geometry.gpu_set(views))
    samples = reflect.sphere_samples(scene, ORIGIN, ORIGIN, 0.6, 1500, 1, (LOW, HIGH))
    settings = ColourSettings()
    metal = fresnel.load_metal("Au")
    metals = [fits.FittedMetal(metal, tuple(fits.fit_models(metal, ["f82"])))]
    provenance = fits.Provenance("t", settings, "lsq", "cos", 512, "t")
    return cube, samples, metals, provenance


@pytest.mark.gl
@pytest.mark.parametrize("target", TARGETS)
def test_the_reflections_compute_the_mirrors_and_the_glsls_numbers(
    room: tuple, target: str
) -> None:
    _tools(target)
    cube, s, metals, provenance = room
    items = [
        fits.EmittedReflector(
            f"Ball {k}",
            "o",
            tuple(ORIGIN),  # type: ignore[arg-type]
            tuple(LOW),  # type: ignore[arg-type]
            tuple(HIGH),  # type: ignore[arg-type]
            reflect.Method.parse(k),
            "fresnel_au",
            32,
            "-",
        )
        for k in KNOBS
    ]
    files = _files(
        [
            lambda t: fits.fresnel_part(metals, provenance, t),
            lambda t: fits.reflect_part(items, t),
        ],
        [target],
    )
    cubes = {"sf_environment": np.asarray(cube.rgba, np.float32)}
    language = fits.target_language(target)[0]
    env = language.texture_argument("sf_environment", cube=True)
    eye = np.array([0.5, 0.3, 0.9])
    view = (s.x - eye) / np.linalg.norm(s.x - eye, axis=1, keepdims=True)
    for item in items:
        name = f"reflect_{item.identifier}"
        values = glrun.run_samples(
            target, files[target], f"{name}_lookup({env}, a, b)", [s.x, s.r], cubes=cubes
        )
        # against the JAX mirror in float64, as the GLSL's own test holds it
        mirror = reflect.evaluate(item.method, cube, s, ORIGIN, (LOW, HIGH))
        angle = reflect.angles_between(values[:, :3].astype(np.float64), mirror.direction)
        assert np.mean(angle > 1e-3) <= 1e-3, (item.method.knob, float(np.max(angle)))
        np.testing.assert_array_equal(np.rint(values[:, 3]).astype(int), mirror.code)
        # against the GLSL on the GPU, through the check the runs gate on
        glsl = glrun.run_samples(
            "glsl",
            files["glsl330"],
            f"{name}_lookup(sf_environment, a, b)",
            [s.x, s.r],
            cubes=cubes,
        )

        def call(lang: fits.Language, n: str = name) -> str:
            return f"{n}_lookup({lang.texture_argument('sf_environment', True)}, a, b)"

        (lookup,) = fits.check_sample_function(
            files, [target], f"{name}_lookup", call, [s.x, s.r], glsl, item=item.name,
            candidate=item.method.knob, cubes=cubes, direction=True,
        )  # fmt: skip
        assert lookup.share is not None and lookup.measured <= fits.TARGET_SHARE
        four = language.type_name("vec4")
        colour = glrun.run_samples(
            target, files[target], f"{four}({name}({env}, a, b, c), 1.0)", [s.x, s.normal, view],
            cubes=cubes,
        )  # fmt: skip
        reference = glrun.run_samples(
            "glsl", files["glsl330"], f"vec4({name}(sf_environment, a, b, c), 1.0)",
            [s.x, s.normal, view], cubes=cubes,
        )  # fmt: skip
        scale = float(np.max(np.abs(reference)))
        difference = float(np.max(np.abs(colour - reference))) / scale
        assert difference <= fits.sample_tolerance(target), (item.method.knob, difference)


def _texels() -> clustering.CubeTexels:
    texels = clustering.box_texels(1.0, WALLS, 32)
    rng = np.random.default_rng(9)
    normal = texels.normal + 0.05 * rng.normal(size=texels.normal.shape)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return texels._replace(origin=np.array([0.15, -0.2, 0.05]), normal=normal)


@pytest.mark.gl
@pytest.mark.parametrize("target", TARGETS)
def test_the_clusters_compute_the_jax_sums_and_the_glsls_numbers(target: str) -> None:
    _tools(target)
    texels, side = _texels(), 4
    gpu_clusters, texture = clustering.run_reduction(texels, side)
    language = fits.target_language(target)[0]
    # the reduction: every output texel, against JAX's float64 reduction
    height, width = texture.shape[:2]
    columns, rows = np.meshgrid(np.arange(width), np.arange(height))
    pixels = np.stack([columns.ravel(), rows.ravel(), np.zeros(columns.size)], 1).astype(float)
    integer = language.type_name("int")
    reduced = glrun.run_samples(
        target,
        clustering.shader_source(["sf_cluster_reduce"], language.name),
        f"sf_cluster_reduce(sf_radiance, sf_position, sf_normal, {texels.size}, {side}, "
        f"{language.vector(np.asarray(texels.origin), False)}, "
        f"{language.type_name('ivec2')}({integer}(a.x), {integer}(a.y)))",
        [pixels],
        textures=clustering.reduction_textures(texels),
    )
    expected = clustering.clusters_texture(clustering.reduce(texels, side), side).reshape(-1, 4)
    scale = float(np.max(np.abs(expected)))
    assert float(np.max(np.abs(reduced - expected))) <= REDUCTION * scale
    assert float(np.max(np.abs(reduced - texture.reshape(-1, 4)))) <= (
        fits.sample_tolerance(target) * float(np.max(np.abs(texture)))
    )
    # every variant and lobe, on the GPU's clusters, against the float64 sums
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.8, 0.8, (200, 3))
    n = rng.normal(size=(200, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    towards_eye = rng.normal(size=(200, 3))
    towards_eye *= np.sign(np.sum(towards_eye * n, axis=1, keepdims=True))
    towards_eye /= np.linalg.norm(towards_eye, axis=1, keepdims=True)
    items = [
        fits.EmittedReceiver(
            f"r {variant} {lobe}",
            "centre",
            tuple(texels.origin),  # type: ignore[arg-type]
            side,
            variant,
            clustering.Lobe.parse(lobe),
            "fresnel_au" if lobe != "diffuse" else None,
            None if lobe != "diffuse" else (0.5, 0.5, 0.5),
            texels.size,
            "-",
        )
        for variant in clustering.VARIANTS
        for lobe in ("diffuse", "phong:40", "ggx:0.2")
    ]
    metal = fresnel.load_metal("Au")
    metals = [fits.FittedMetal(metal, tuple(fits.fit_models(metal, ["schlick"])))]
    provenance = fits.Provenance("t", ColourSettings(), "lsq", "cos", 512, "t")
    files = _files(
        [
            lambda t: fits.fresnel_part(metals, provenance, t),
            lambda t: fits.clustering_part(items, t),
        ],
        [target],
    )
    four = language.type_name("vec4")
    for item in items:
        name = f"clustering_{item.identifier}_lobe"
        values = glrun.run_samples(
            target,
            files[target],
            f"{four}({name}(sf_clusters, a, b, c), 1.0)",
            [x, n, -towards_eye],
            textures={"sf_clusters": texture},
        )[:, :3]
        expected = clustering.shade(item.variant, item.lobe, gpu_clusters, x, n, towards_eye)
        scale = max(float(np.max(np.abs(expected))), 1e-30)
        assert float(np.max(np.abs(values - expected))) <= SHADING * scale, name


@pytest.mark.gl
@pytest.mark.parametrize("language", ["glsl", "hlsl", "msl", "wgsl"])
def test_each_language_reads_the_texels_it_is_pointed_at(language: str) -> None:
    """Texture plumbing: a cube map read at its texel centres and a 2-D texture fetched at
    every texel give those texels' (known) values exactly, in every language."""
    _tools({"glsl": "glsl330"}.get(language, language))
    size = 4
    rng = np.random.default_rng(5)
    faces = rng.uniform(0.0, 1.0, (6, size, size, 4)).astype(np.float32)
    image = rng.uniform(0.0, 1.0, (3, 5, 4)).astype(np.float32)
    face, row, column = np.meshgrid(np.arange(6), np.arange(size), np.arange(size), indexing="ij")
    s = (column.ravel() + 0.5) / size * 2.0 - 1.0
    t = (row.ravel() + 0.5) / size * 2.0 - 1.0
    basis = geometry.CUBE_FACE_BASIS[face.ravel()]  # rows map a direction to (sc, tc, ma)
    directions = np.einsum("nji,nj->ni", basis, np.stack([s, t, np.ones_like(s)], 1))
    rows, cols = np.meshgrid(np.arange(3), np.arange(5), indexing="ij")
    where = np.stack([cols.ravel(), rows.ravel(), np.zeros(rows.size)], 1).astype(float)
    texture_call = {
        "glsl": "texelFetch(sf_image, ivec2(a.xy), 0)",
        "hlsl": "sf_image.Load(int3(int2(a.xy), 0))",
        "msl": "sf_image.read(uint2(uint(a.x), uint(a.y)), 0)",
        "wgsl": "textureLoad(sf_image, vec2<i32>(a.xy), 0)",
    }[language]
    cube_call = fits.LANGUAGES[language].sample_cube("sf_cube", "a")
    library = "#version 330\n" if language == "glsl" else ""
    read = glrun.run_samples(language, library, cube_call, [directions], cubes={"sf_cube": faces})
    np.testing.assert_array_equal(read, faces.reshape(-1, 4))
    fetched = glrun.run_samples(
        language, library, texture_call, [where], textures={"sf_image": image}
    )
    np.testing.assert_array_equal(fetched, image.reshape(-1, 4))


def test_bad_texture_names_are_refused() -> None:
    for bad in ("sf_in_a", "environment", "sf_coord", "sf x"):
        with pytest.raises(ValueError, match="a texture's name is sf_<name>"):
            glrun.run_samples("hlsl", "", "a", [np.zeros((1, 3))], textures={bad: np.zeros((1, 1))})
    with pytest.raises(ValueError, match=r"a cube map is \(6, n, n, c\)"):
        glrun.run_samples(
            "msl", "", "a", [np.zeros((1, 3))], cubes={"sf_c": np.zeros((5, 2, 2, 4))}
        )


@pytest.mark.parametrize("package", ["reflect", "clustering"])
def test_every_glsl_function_has_its_three_twins(package: str) -> None:
    root = resources.files(f"shadefit.{package}")
    functions = sorted(
        p.name.removesuffix(".glsl")
        for p in root.joinpath("glsl").iterdir()
        if p.name.endswith(".glsl")
    )
    assert functions
    for language, (folder, suffix) in glrun.LANGUAGE_FILES.items():
        names = {
            p.name.removesuffix(suffix)
            for p in root.joinpath(folder).iterdir()
            if p.name.endswith(suffix)
        }
        assert set(functions) <= names, (language, sorted(set(functions) - names))
        source = importlib.import_module(f"shadefit.{package}").shader_source(functions, language)
        for function in functions:  # resolved with everything they require
            assert function in source


def test_scene_names_reach_only_identifiers_and_escaped_comments() -> None:
    evil = "Ball */ #define x 1\nfn evil() {}\\"
    reflector = fits.EmittedReflector(
        evil, evil, (0.0, 0.0, 0.0), (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0),
        reflect.Method.parse("robust:4x1"), "fresnel_au", 32, evil,
    )  # fmt: skip
    receiver = fits.EmittedReceiver(
        evil, evil, (0.0, 0.0, 0.0), 2, "point", clustering.Lobe.parse("diffuse"), None,
        (0.5, 0.5, 0.5), 32, evil,
    )  # fmt: skip
    for target in TARGETS:
        for part, name in (
            (fits.reflect_part([reflector], target), f"reflect_{reflector.identifier}"),
            (fits.clustering_part([receiver], target), f"clustering_{receiver.identifier}"),
        ):
            text = fits.assemble_shader(
                [part], version="t", command=evil, settings=ColourSettings(), target=target
            )
            assert name in text and reflector.identifier == "ball_define_x_1_fn_evil"
            for line in text.splitlines():
                code = line.split("//")[0]
                assert "fn evil" not in code and "*/" not in code, line
                assert not line.endswith("\\"), line
                if code.startswith("#define"):  # only the library's guards
                    assert re.fullmatch(r"#define SF_[A-Z0-9_]+", code), line


@pytest.mark.gl
def test_the_texture_functions_cost_what_glsl_costs_in_transcendentals() -> None:
    """The same function in HLSL costs the GLSL's transcendentals; HLSL's ``?:`` and
    ``||`` select where GLSL's branch, so its instruction count is never larger
    (benchmarks/bench_target_costs.py prints every function)."""
    for command, package in (("glslangValidator", "glslang-tools"), ("spirv-opt", "spirv-tools")):
        require_tool(command, package)
    glsl_language, hlsl_language = fits.LANGUAGES["glsl"], fits.LANGUAGES["hlsl"]
    method = reflect.Method.parse("secant:2")
    for function, call, kwargs in (
        (
            "sf_reflect_secant",
            lambda L: reflect.method_call(
                method, "a", "normalize(b)", "a", "b", L.texture_argument("sf_e", cube=True)
            ),
            {"inputs": 2, "cubes": ["sf_e"]},
        ),
        (
            "sf_cluster_oriented",
            lambda L: "sf_cluster_oriented(sf_c, 4, 7, a, b)",
            {"inputs": 2, "textures": ["sf_c"]},
        ),
        (
            "sf_lobe_ggx",
            lambda L: f"{L.type_name('vec4')}(sf_lobe_ggx(a, b, c, 0.3, 0.2, 0.1), 0.0, 1.0)",
            {},
        ),
    ):
        package = reflect if function.startswith("sf_reflect") else clustering
        glsl, hlsl = (
            glrun.spirv_cost_samples(
                L.name, package.shader_source([function], L.name), call(L), **kwargs
            )
            for L in (glsl_language, hlsl_language)
        )
        assert glsl.transcendental == hlsl.transcendental >= 1, function
        assert hlsl.instructions <= glsl.instructions, function
