"""Refraction by distance impostors (issue 29) against closed forms and the exact trace:
the glass's own map against the sphere's and the box's distances; a sphere's exit found
exactly from the thesis's start (the chord); the exit direction converging at first
order in the texel size to the exact trace's; the box proxy exact on a box, total
internal reflections included; the classical baseline's one refraction; the knob
grammar; and the emitted functions in GLSL on the GPU against the JAX mirror, and in
HLSL, Metal and WGSL against the GLSL."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from shadefit import fits, fresnel, geometry, glrun, reflect
from shadefit.fresnel import ColourSettings, dielectric_fresnel, float64
from tests.conftest import require_target

LOW = np.array([-2.5, 0.0, -2.25])
HIGH = np.array([2.5, 3.0, 2.25])
PROBE = np.array([0.0, 1.0, 0.0])
EYE = np.array([0.3, 1.4, 2.0])
SPHERE = geometry.GlassSphere((0.0, 1.0, 0.0), 0.3)
BOX = geometry.GlassBox((-0.25, 0.75, -0.25), (0.25, 1.25, 0.25))
ETA = 1.5
#: float32 on the GPU against float64: the share of rays whose direction may differ by
#: more than MIRROR_ANGLE degrees (a texel boundary crossed under rounding).
MIRROR_ANGLE = 1e-3
MIRROR_SHARE = 2e-3
#: The GPU's transmitted weight against the mirror's (float32 Schlick).
WEIGHT_TOLERANCE = 2e-5
#: The other targets against the GLSL, relative to the largest value.
TARGET_TOLERANCE = 1e-5


@pytest.fixture(scope="module")
def room() -> geometry.CompiledScene:
    colours = ((0.9, 0.6, 0.3), (0.1, 0.2, 0.4))
    wall = geometry.Surface("w", "emitter", geometry.Pattern("checker", colours, size=0.25))
    scene = geometry.SceneGeometry(tuple(LOW), tuple(HIGH), ("w",) * 6, {"w": wall})  # type: ignore[arg-type]
    return scene.compile()


@pytest.fixture(scope="module")
def room_map(room: geometry.CompiledScene) -> reflect.CubeMap:
    views = geometry.ViewSet("cube:o", tuple(geometry.cube_views(tuple(PROBE), 64)), room)  # type: ignore[arg-type]
    return reflect.cube_map(geometry.traced_set(views))


def _samples(glass: geometry.GlassSphere | geometry.GlassBox, count: int) -> reflect.GlassSamples:
    rng = np.random.default_rng(7)
    centre = np.asarray(geometry.glass_centre(glass))
    return reflect.glass_samples(glass, EYE, centre + rng.uniform(-0.35, 0.35, (count, 3)) - EYE)


def _box(glass: geometry.GlassSphere | geometry.GlassBox) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(glass, geometry.GlassSphere):
        return np.full(3, -glass.radius), np.full(3, glass.radius)
    centre = np.asarray(geometry.glass_centre(glass))
    return np.asarray(glass.low) - centre, np.asarray(glass.high) - centre


def _lookup(
    knob: str,
    glass: geometry.GlassSphere | geometry.GlassBox,
    glass_map: reflect.CubeMap,
    room_map: reflect.CubeMap,
    s: reflect.GlassSamples,
    eta: float = ETA,
    reflectance: fits.EmittedFresnel | None = None,
) -> reflect.RefractLookup:
    low, high = _box(glass)
    with float64():
        found = reflect.refract_lookup(
            reflect.RefractMethod.parse(knob),
            glass_map,
            jnp.asarray(geometry.glass_centre(glass), jnp.float64),
            (jnp.asarray(low), jnp.asarray(high)),
            room_map,
            jnp.asarray(PROBE),
            (jnp.asarray(LOW), jnp.asarray(HIGH)),
            jnp.asarray(s.x),
            jnp.asarray(s.view),
            jnp.asarray(s.normal),
            eta,
            reflect.channel_reflectance(reflectance, eta, 0),
        )
        return reflect.RefractLookup(*(np.asarray(a) for a in found))


def _exact(
    glass: geometry.GlassSphere | geometry.GlassBox, s: reflect.GlassSamples
) -> geometry.GlassPath:
    with float64():
        path = geometry.trace_glass(glass, s.origin, s.view, ETA, max_internal=16)
        return geometry.GlassPath(*(np.asarray(a) for a in path))


def test_the_glass_map_stores_the_closed_form_distances_and_normals() -> None:
    directions = geometry.cube_directions(16)
    unit = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    sphere = reflect.glass_map(SPHERE, 16)
    np.testing.assert_allclose(sphere.rgba[..., 3], SPHERE.radius, rtol=1e-14)
    np.testing.assert_allclose(sphere.rgba[..., :3], unit, atol=1e-14)
    box = reflect.glass_map(BOX, 16)
    half = 0.25
    distance = half / np.max(np.abs(unit), axis=-1)  # the slab closed form from the centre
    np.testing.assert_allclose(box.rgba[..., 3], distance, rtol=1e-13)
    axis = np.argmax(np.abs(unit), axis=-1)
    expected = np.zeros_like(unit)
    np.put_along_axis(
        expected, axis[..., None], np.sign(np.take_along_axis(unit, axis[..., None], -1)), -1
    )
    np.testing.assert_array_equal(box.rgba[..., :3], expected)
    with pytest.raises(ValueError, match="1 to 4096"):
        reflect.glass_map(SPHERE, 0)


def test_a_spheres_exit_is_the_chord_from_the_thesis_start(room_map: reflect.CubeMap) -> None:
    """On a sphere every texel stores the radius, so the start d0 from half way along
    the chord is the exit itself: the closed-form chord x + t·(−2 (x − c)·t)."""
    s = _samples(SPHERE, 800)
    glass_map = reflect.glass_map(SPHERE, 64)
    t, _ = geometry.refract(s.view, s.normal, np.full(len(s), ETA))
    t = np.asarray(t)
    relative = s.x - np.asarray(SPHERE.centre)
    chord = s.x + t * (-2 * np.sum(relative * t, axis=1))[:, None]
    for knob in ("fixed_point:0/classical", "secant:2/classical", "guarded:3/classical"):
        found = _lookup(knob, SPHERE, glass_map, room_map, s)
        first = found.segments == 1
        # a sphere never reflects totally inside, but a texel's normal may, at the rim
        assert first.mean() > 0.97, knob
        np.testing.assert_allclose(found.exit_point[first], chord[first], atol=1e-12)


def test_the_exit_direction_converges_at_first_order_in_the_texel(
    room_map: reflect.CubeMap,
) -> None:
    """The exit point is exact on a sphere; its direction errs only by the texel's
    normal: the median error against the exact trace halves as the map's side doubles."""
    s = _samples(SPHERE, 1500)
    exact = _exact(SPHERE, s)
    medians = []
    for size in (32, 64, 128):
        found = _lookup(
            "fixed_point:0/classical", SPHERE, reflect.glass_map(SPHERE, size), room_map, s
        )
        ok = found.code == 0
        medians.append(
            np.median(reflect.angles_between(found.exit_direction[ok], exact.exit_direction[ok]))
        )
    ratios = np.asarray(medians[:-1]) / np.asarray(medians[1:])
    assert np.all((ratios > 1.6) & (ratios < 2.5)), medians


def test_the_box_proxy_is_exact_on_a_box_through_total_internal_reflections(
    room_map: reflect.CubeMap,
) -> None:
    s = _samples(BOX, 1500)
    exact = _exact(BOX, s)
    found = _lookup("box/classical", BOX, reflect.glass_map(BOX, 64), room_map, s)
    # away from the edges, where a texel's normal is the face's own
    centre = np.asarray(geometry.glass_centre(BOX))
    ok = (found.code == 0) & (exact.bounces <= 1)
    edge = np.sort(np.abs(exact.exit_point - centre), axis=1)[:, 1] > 0.24
    keep = ok & ~edge
    assert keep.mean() > 0.8
    assert (exact.bounces[keep] == 1).mean() > 0.2  # total internal reflections among them
    np.testing.assert_array_equal(found.segments[keep], exact.bounces[keep] + 1)
    np.testing.assert_allclose(found.exit_point[keep], exact.exit_point[keep], atol=1e-9)
    np.testing.assert_allclose(found.exit_direction[keep], exact.exit_direction[keep], atol=1e-9)


def test_classical_refracts_once_and_reads_at_infinity(room_map: reflect.CubeMap) -> None:
    s = _samples(SPHERE, 300)
    found = _lookup("classical", SPHERE, reflect.glass_map(SPHERE, 8), room_map, s)
    cos_i = -np.sum(s.view * s.normal, axis=1)
    sin_t = np.sqrt(1 - cos_i**2) / ETA  # Snell
    cos_between = np.sum(found.direction * s.view, axis=1)  # the deviation from the eye ray
    np.testing.assert_allclose(
        np.arccos(np.clip(cos_between, -1, 1)), np.arccos(cos_i) - np.arcsin(sin_t), atol=1e-9
    )
    f0 = ((ETA - 1) / (ETA + 1)) ** 2
    np.testing.assert_allclose(found.weight, 1 - (f0 + (1 - f0) * (1 - cos_i) ** 5), rtol=1e-12)
    assert not found.code.any() and not found.segments.any()


def test_the_reference_weights_are_the_spheres_closed_form_and_the_methods_are_measured(
    room: geometry.CompiledScene, room_map: reflect.CubeMap
) -> None:
    """A sphere's path meets both interfaces at the same angle (every plane of incidence
    holds the centre), so per polarisation T = (1 − R)² and the exit's internal part is
    R: the reference's averages against that closed form; and classical is measured
    worse than a search."""
    s = _samples(SPHERE, 600)
    etas = (1.51, 1.517, 1.527)
    reference = reflect.glass_reference(SPHERE, room, s, etas)
    assert reference.colour.shape == (len(s), 3)
    assert not reference.bounces.any() and not reference.trapped.any()
    cos_i = np.clip(-np.sum(s.view * s.normal, axis=1), 0, 1)
    with float64():
        for c, eta in enumerate(etas):
            f = dielectric_fresnel(jnp.asarray(cos_i), eta)
            rs, rp = np.asarray(f.rs), np.asarray(f.rp)
            np.testing.assert_allclose(reference.reflectance[:, c], (rs + rp) / 2, atol=1e-13)
            expected = ((1 - rs) ** 2 + (1 - rp) ** 2) / 2
            np.testing.assert_allclose(reference.transmittance[:, c], expected, atol=1e-12)
            np.testing.assert_allclose(reference.internal[:, c], (rs + rp) / 2, atol=1e-12)
    glass_map = reflect.glass_map(SPHERE, 64)
    measured = {
        knob: reflect.refract_measure(
            reflect.RefractMethod.parse(knob),
            glass_map,
            SPHERE,
            room_map,
            PROBE,
            (LOW, HIGH),
            s,
            etas,
            reference,
        )[0]
        for knob in ("classical", "fixed_point:0/fixed_point:2")
    }
    assert measured["fixed_point:0/fixed_point:2"].p99_angle < measured["classical"].p99_angle
    for m in measured.values():  # the split's two parts bound the whole (triangle inequality)
        assert abs(m.weights_rmse - m.lookup_rmse) <= m.radiance_rmse + 1e-12
        assert m.radiance_rmse <= m.weights_rmse + m.lookup_rmse + 1e-12
    assert measured["classical"].internal == 0.0 and measured["classical"].trapped == 0.0
    with pytest.raises(ValueError, match="three channel indices"):
        reflect.glass_reference(SPHERE, room, s, (1.5, 0.9, 1.5))


def test_refraction_knobs() -> None:
    m = reflect.RefractMethod.parse("secant:2/robust:8x2")
    assert m.knob == "secant:2/robust:8x2"
    assert m.fetches() == reflect.fetches(m.exit) + reflect.fetches(m.environment)  # type: ignore[arg-type]
    assert reflect.RefractMethod.parse("classical").fetches() == 1
    for bad, message in (
        ("classical/secant:2", "cannot find an exit"),
        ("secant/fixed_point:2", "give secant's counts"),
        ("secant:2", "EXIT/ENVIRONMENT"),
        ("secant:2/fog", "unknown method"),
        ("secant:99/classical", "0–64"),
    ):
        with pytest.raises(ValueError, match=message):
            reflect.RefractMethod.parse(bad)


def _emitted(
    knob: str, glass: geometry.GlassSphere | geometry.GlassBox, fresnel: str = ""
) -> fits.EmittedGlass:
    low, high = _box(glass)
    return fits.EmittedGlass(
        "glass ball\nvoid evil",
        "BK7",
        "probe",
        tuple(PROBE),  # type: ignore[arg-type]
        tuple(LOW),  # type: ignore[arg-type]
        tuple(HIGH),  # type: ignore[arg-type]
        geometry.glass_centre(glass),
        tuple(low),  # type: ignore[arg-type]
        tuple(high),  # type: ignore[arg-type]
        (ETA, 1.517, 1.527),  # red: ETA, as the JAX mirror's
        reflect.RefractMethod.parse(knob),
        64,
        "measured",
        fresnel,
    )


def _shader(
    items: list[fits.EmittedGlass], target: str, fresnel: fits.ShaderPart | None = None
) -> str:
    return fits.assemble_shader(
        [*([fresnel] if fresnel else []), fits.refract_part(items, target)],
        version="test",
        command="pytest",
        settings=ColourSettings(),
        target=target,
    )


def test_a_glass_name_cannot_reach_the_code() -> None:
    item = _emitted("secant:2/fixed_point:2", SPHERE)
    assert item.identifier == "glass_ball_void_evil"
    source = _shader([item], "glsl330")
    assert "refract_glass_ball_void_evil(" in source
    assert "\nvoid evil" not in source  # the name stays inside its comments
    with pytest.raises(ValueError, match="share a GLSL name"):
        fits.refract_part([item, item], "glsl330")
    with pytest.raises(ValueError, match="no glasses"):
        fits.refract_part([], "hlsl")


CASES = [
    (SPHERE, "classical"),
    (SPHERE, "fixed_point:0/fixed_point:2"),
    (SPHERE, "secant:2/secant:2"),
    (BOX, "box/box"),
    (BOX, "guarded:3/fixed_point:2"),
    (BOX, "robust:8x2/robust:8x2"),
]


@pytest.mark.gl
@pytest.mark.parametrize(("glass", "knob"), CASES)
def test_the_emitted_ray_agrees_with_the_jax_mirror_on_the_gpu(
    glass: geometry.GlassSphere | geometry.GlassBox, knob: str, room_map: reflect.CubeMap
) -> None:
    s = _samples(glass, 1500)
    glass_map = reflect.glass_map(glass, 64)
    cubes = {
        "sf_glass": np.asarray(glass_map.rgba, np.float32),
        "sf_room": np.asarray(room_map.rgba, np.float32),
    }
    gpu = glrun.render_samples(
        _shader([_emitted(knob, glass)], "glsl330"),
        "refract_glass_ball_void_evil_ray(sf_glass, sf_room, a, b, c, vec3(1.0, 0.0, 0.0))",
        [s.x, s.normal, s.view],
        cubes=cubes,
        name="refract",
    )
    mirror = _lookup(knob, glass, glass_map, room_map, s)
    angle = reflect.angles_between(gpu[:, :3], mirror.direction)
    assert np.mean(angle > MIRROR_ANGLE) <= MIRROR_SHARE, knob
    # the weight too, but where float32 crosses a texel into a total internal reflection
    assert np.mean(np.abs(gpu[:, 3] - mirror.weight) > WEIGHT_TOLERANCE) <= MIRROR_SHARE, knob


@pytest.mark.gl
@pytest.mark.parametrize("target", ["hlsl", "msl", "wgsl"])
def test_the_other_targets_agree_with_the_glsl(target: str, room_map: reflect.CubeMap) -> None:
    require_target(target)
    s = _samples(BOX, 600)
    glass_map = reflect.glass_map(BOX, 32)
    cubes = {
        "sf_glass": np.asarray(glass_map.rgba, np.float32),
        "sf_room": np.asarray(room_map.rgba, np.float32),
    }
    item = _emitted("guarded:3/robust:8x2", BOX)
    language, _ = fits.target_language(target)
    glsl_language, _ = fits.target_language("glsl330")
    for function in ("refract_glass_ball_void_evil_ray", "refract_glass_ball_void_evil"):

        def call(lang: fits.Language, function: str = function) -> str:
            args = (
                f"{lang.texture_argument('sf_glass', True)}, "
                f"{lang.texture_argument('sf_room', True)}, a, b, c"
            )
            if function.endswith("_ray"):
                return f"{function}({args}, {lang.float3}(1.0, 0.0, 0.0))"
            return f"{lang.type_name('vec4')}({function}({args}), 1.0)"

        values = {}
        for lang, name in ((glsl_language, "glsl330"), (language, target)):
            values[name] = glrun.run_samples(
                lang.name, _shader([item], name), call(lang), [s.x, s.normal, s.view],
                cubes=cubes, name="refract",
            )  # fmt: skip
        scale = np.max(np.abs(values["glsl330"]))
        np.testing.assert_allclose(
            values[target], values["glsl330"], atol=TARGET_TOLERANCE * scale, err_msg=function
        )


@pytest.mark.gl
def test_a_glass_of_a_material_weighs_by_its_emitted_fresnel(room_map: reflect.CubeMap) -> None:
    """A glass made of a [materials] glass calls that material's ``fresnel_<glass>`` at
    both interfaces: the GPU's weight is the JAX mirror's with the same fitted model,
    and not Schlick's from n (the two differ by up to 0.02 near grazing for BK7)."""
    settings = ColourSettings()
    material = fresnel.glass_material("BK7")
    fit = fits.fit_models(material, ["lazanyi"], settings=settings)[0]
    part = fits.fresnel_part(
        [fits.FittedMetal(material, (fit,))],
        fits.Provenance("t", settings, "lsq", "cos", 512, "t"),
        "glsl330",
    )
    emitted = fits.EmittedFresnel.of("fresnel_bk7", fit)
    s = _samples(SPHERE, 1500)
    glass_map = reflect.glass_map(SPHERE, 64)
    cubes = {
        "sf_glass": np.asarray(glass_map.rgba, np.float32),
        "sf_room": np.asarray(room_map.rgba, np.float32),
    }
    knob = "fixed_point:0/fixed_point:2"
    source = _shader([_emitted(knob, SPHERE, "fresnel_bk7")], "glsl330", part)
    assert "dot(fresnel_bk7(" in source and "sf_refract_schlick(eta" not in source
    gpu = glrun.render_samples(
        source,
        "refract_glass_ball_void_evil_ray(sf_glass, sf_room, a, b, c, vec3(1.0, 0.0, 0.0))",
        [s.x, s.normal, s.view],
        cubes=cubes,
        name="refract",
    )
    fitted = _lookup(knob, SPHERE, glass_map, room_map, s, reflectance=emitted)
    schlick = _lookup(knob, SPHERE, glass_map, room_map, s)
    assert np.mean(np.abs(gpu[:, 3] - fitted.weight) > WEIGHT_TOLERANCE) <= MIRROR_SHARE
    assert np.mean(np.abs(gpu[:, 3] - schlick.weight) > WEIGHT_TOLERANCE) > 0.5
