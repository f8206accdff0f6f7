"""Thesis II's lookups against closed forms: an empty box room, whose wall hits the slab
method gives independently of the tracer; the plane property (one regula falsi step
inside a bracket on one face is exact); the fixed-point step's exactness through the
reference point; every fallback defined and finite; the cube map's texel lookup against
the views' texel directions; and the GLSL twins against the JAX mirror on the GPU."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from shadefit import geometry, reflect
from shadefit.fresnel import float64
from shadefit.reflect._methods import FLAT_SECANT

LOW = np.array([-2.5, 0.0, -2.25])
HIGH = np.array([2.5, 3.0, 2.25])
ORIGIN = np.array([0.3, 1.2, -0.4])
ROOM = (LOW, HIGH)
#: The reference ray starts 1e-7 m off the surface (reflect.RAY_OFFSET): an exact lookup
#: is within this angle (degrees) of its hit.
OFFSET_ANGLE = 1e-4


def _slab(x: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Closed form: where rays from inside the box leave it (world)."""
    with np.errstate(divide="ignore"):
        t = np.maximum((LOW - x) / r, (HIGH - x) / r)
    return x + r * np.min(t, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def empty_room() -> geometry.CompiledScene:
    colours = ((0.9, 0.6, 0.3), (0.1, 0.2, 0.4))
    wall = geometry.Surface("w", "emitter", geometry.Pattern("checker", colours, size=0.25))
    scene = geometry.SceneGeometry(tuple(LOW), tuple(HIGH), ("w",) * 6, {"w": wall})  # type: ignore[arg-type]
    return scene.compile()


@pytest.fixture(scope="module")
def exact(empty_room: geometry.CompiledScene) -> reflect.ExactEnvironment:
    with float64():
        return reflect.ExactEnvironment(
            geometry.scene_arrays(empty_room), jnp.asarray(ORIGIN, jnp.float64)
        )


def _samples(
    scene: geometry.CompiledScene, radius: float, count: int = 2000, seed: int = 1
) -> reflect.Samples:
    return reflect.sphere_samples(scene, ORIGIN, ORIGIN, radius, count, seed, ROOM)


def test_the_reference_hits_are_the_closed_form_wall_hits(
    empty_room: geometry.CompiledScene,
) -> None:
    s = _samples(empty_room, 0.5)
    assert len(s) == 2000 and not s.hidden.any()
    start = s.x + reflect.RAY_OFFSET * s.normal  # the reference starts off the surface
    np.testing.assert_allclose(s.hit, _slab(start, s.r), atol=1e-9)


def test_classical_reads_the_reflection_direction(
    empty_room: geometry.CompiledScene, exact: reflect.ExactEnvironment
) -> None:
    s = _samples(empty_room, 0.5)
    found = reflect.evaluate(reflect.Method("classical"), exact, s, ORIGIN, ROOM)
    np.testing.assert_array_equal(found.direction, s.r)
    truth = _slab(s.x + reflect.RAY_OFFSET * s.normal, s.r) - ORIGIN
    cos = np.sum(truth * s.r, axis=1) / np.linalg.norm(truth, axis=1)
    expected = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    np.testing.assert_allclose(reflect.angles(found.direction, s, ORIGIN), expected, atol=1e-6)


def test_the_box_proxy_is_exact_when_the_room_is_the_box(
    empty_room: geometry.CompiledScene, exact: reflect.ExactEnvironment
) -> None:
    s = _samples(empty_room, 1.0)
    m = reflect.measure(reflect.Method("box"), exact, s, ORIGIN, ROOM)
    assert m.max_angle < OFFSET_ANGLE and m.wrong_surface == 0.0


def test_one_fixed_point_step_through_the_reference_point_is_exact(
    exact: reflect.ExactEnvironment,
) -> None:
    rng = np.random.default_rng(3)
    r = rng.normal(size=(500, 3))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    x = np.zeros_like(r)  # the shaded point at the reference point
    with float64():
        box = (jnp.asarray(LOW - ORIGIN), jnp.asarray(HIGH - ORIGIN))
        found = reflect.lookup(
            reflect.Method("fixed_point", 1), exact, jnp.asarray(x), jnp.asarray(r), box
        )
        d = np.asarray(found.d)
    walls = _slab(ORIGIN + x, r) - ORIGIN
    np.testing.assert_allclose(d, np.linalg.norm(walls, axis=1), rtol=1e-12)


def test_the_fixed_point_iteration_converges_for_a_small_reflector(
    empty_room: geometry.CompiledScene, exact: reflect.ExactEnvironment
) -> None:
    s = _samples(empty_room, 0.2)
    errors = [
        reflect.measure(reflect.Method("fixed_point", n), exact, s, ORIGIN, ROOM).p99_angle
        for n in (0, 1, 2, 8)
    ]
    assert errors[0] > errors[1] > errors[2] > errors[3] and errors[3] < OFFSET_ANGLE


def test_one_regula_falsi_step_on_a_face_is_exact(
    empty_room: geometry.CompiledScene, exact: reflect.ExactEnvironment
) -> None:
    """DESIGN.md II: on a plane the residual is linear in d, so one step between
    bracketing guesses on the same face is exact (the error lives at edges)."""
    s = _samples(empty_room, 1.0)
    found = reflect.evaluate(reflect.Method("robust", 1, 64), exact, s, ORIGIN, ROOM)
    angle = reflect.angles(found.direction, s, ORIGIN)
    assert np.median(angle) < OFFSET_ANGLE and np.mean(angle < OFFSET_ANGLE) > 0.97
    assert np.all(found.code == 0)


def _cluttered_room() -> geometry.CompiledScene:
    """The box room with a pillar and a stool between the reference point and the walls:
    depth discontinuities everywhere the fixed point looks."""
    colours = ((0.9, 0.6, 0.3), (0.1, 0.2, 0.4))
    wall = geometry.Surface("w", "emitter", geometry.Pattern("checker", colours, size=0.25))
    grey = geometry.Surface("g", "emitter", geometry.Pattern("constant", ((0.5, 0.5, 0.5),)))
    shapes = (
        geometry.Shape(
            "pillar",
            "box",
            "g",
            size=(0.3, 3.0, 0.3),
            transform=geometry.Transform((1.2, 1.5, 0.6)),
        ),
        geometry.Shape(
            "stool",
            "box",
            "g",
            size=(0.6, 0.5, 0.6),
            transform=geometry.Transform((-1.0, 0.25, -1.2)),
        ),
    )
    scene = geometry.SceneGeometry(
        tuple(LOW), tuple(HIGH), ("w",) * 6, {"w": wall, "g": grey}, shapes
    )  # type: ignore[arg-type]
    return scene.compile()


def test_the_guarded_fixed_point_settles_where_the_plain_one_oscillates() -> None:
    """guarded:N takes the fixed point's steps until two iterates' residuals change sign,
    then regula falsi inside that bracket: guarded:0 and :1 are the fixed point itself;
    among a pillar and a stool (depth discontinuities everywhere) the plain iteration's
    p99 angle jumps between the two surfaces with N's parity, the guarded one settles."""
    scene = _cluttered_room()
    exact = reflect.ExactEnvironment(geometry.scene_arrays(scene), jnp.asarray(ORIGIN))
    s = reflect.sphere_samples(scene, ORIGIN, ORIGIN, 0.4, 4000, 3, ROOM)

    def found(knob: str) -> reflect.Lookup:
        with float64():
            x, r = jnp.asarray(s.x - ORIGIN), jnp.asarray(s.r)
            box = (jnp.asarray(LOW - ORIGIN), jnp.asarray(HIGH - ORIGIN))
            return reflect.lookup(reflect.Method.parse(knob), exact, x, r, box)

    for n in (0, 1):
        np.testing.assert_array_equal(found(f"guarded:{n}").d, found(f"fixed_point:{n}").d)
    p99 = {
        method: [reflect.measure(reflect.Method(method, n), exact, s, ORIGIN, ROOM).p99_angle
                 for n in range(2, 7)]
        for method in ("fixed_point", "guarded")
    }  # fmt: skip
    plain, guarded = np.array(p99["fixed_point"]), np.array(p99["guarded"])
    steps = np.diff(plain)  # N = 2 … 6: the plain one alternates with N's parity
    assert np.all(np.abs(steps) > 0.5) and np.all(np.sign(steps[1:]) == -np.sign(steps[:-1]))
    assert np.ptp(guarded[1:]) < 0.1  # from N = 3 on the guarded one has settled
    assert np.all(guarded < plain)


def test_the_secant_step_is_the_line_through_two_residuals() -> None:
    """A synthetic environment: a sphere of radius 2 around o stores |p'| = 2 in every
    direction, so f(d) = 1 − |x + R d|/2; from x = 0 the secant is exact at once."""
    size = 4
    rgba = np.zeros((6, size, size, 4))
    rgba[..., 3] = 2.0
    cube = reflect.CubeMap(rgba, np.zeros((6, size, size), np.int32))
    with float64():
        x = jnp.zeros((3, 3))
        r = jnp.eye(3)
        box = (jnp.full(3, -5.0), jnp.full(3, 5.0))
        for method in (reflect.Method("secant", 1), reflect.Method("fixed_point", 1)):
            d = np.asarray(reflect.lookup(method, cube, x, r, box).d)
            np.testing.assert_allclose(d, 2.0, rtol=1e-12)


def _all(
    environment: reflect.Environment, x: np.ndarray, r: np.ndarray
) -> dict[str, reflect.Lookup]:
    with float64():
        box = (jnp.asarray(LOW - ORIGIN), jnp.asarray(HIGH - ORIGIN))
        out = {}
        for knob in ("classical", "box", "fixed_point:3", "secant:2", "robust:8x2"):
            found = reflect.lookup(
                reflect.Method.parse(knob), environment, jnp.asarray(x), jnp.asarray(r), box
            )
            out[knob] = reflect.Lookup(*(np.asarray(a) for a in found))
        return out


def test_every_fallback_is_defined_and_finite() -> None:
    size = 4
    r = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
    inside = np.zeros((3, 3))
    outside = np.full((3, 3), 10.0)  # beyond the box
    missing = reflect.CubeMap(
        np.dstack([np.zeros((6 * size, size, 3)), np.full((6 * size, size), np.inf)]).reshape(
            6, size, size, 4
        ),
        np.full((6, size, size), -1, np.int32),
    )
    far = np.zeros((6, size, size, 4))
    far[..., 3] = 1e6  # every wall beyond the box: the residual never changes sign
    beyond = reflect.CubeMap(far, np.zeros((6, size, size), np.int32))
    miss = _all(missing, inside, r)
    for knob in ("fixed_point:3", "secant:2"):
        assert np.all(miss[knob].code == 1)
        np.testing.assert_array_equal(miss[knob].direction, r)
    assert np.all(miss["robust:8x2"].code == 2)  # nothing usable to bracket: the proxy
    np.testing.assert_allclose(miss["robust:8x2"].direction, _slab(ORIGIN, r) - ORIGIN)
    no_bracket = _all(beyond, inside, r)["robust:8x2"]
    assert np.all(no_bracket.code == 2)
    out = _all(beyond, outside, r)
    assert np.all(out["box"].code == 3) and np.all(out["robust:8x2"].code == 3)
    np.testing.assert_array_equal(out["box"].direction, r)
    for case in (miss, no_bracket_all := _all(beyond, inside, r), out):
        for found in case.values():
            assert np.all(np.isfinite(found.direction))
            assert np.all(np.linalg.norm(found.direction, axis=1) > 0)
    assert no_bracket_all["classical"].code.tolist() == [0, 0, 0]


def test_the_cube_map_lookup_reads_the_texel_whose_centre_it_is_given() -> None:
    size = 16
    directions = geometry.cube_directions(size)  # (6, n, n, 3), from the views module
    rgba = np.zeros((6, size, size, 4))
    ids = np.arange(6 * size * size, dtype=np.int32).reshape(6, size, size)
    cube = reflect.CubeMap(rgba, ids)
    with float64():
        _, _, shape = reflect.fetch(cube, jnp.asarray(directions.reshape(-1, 3)))
    np.testing.assert_array_equal(np.asarray(shape), ids.reshape(-1))


def test_method_knobs_and_costs() -> None:
    assert reflect.Method.parse("robust:8x2") == reflect.Method("robust", 2, 8)
    assert reflect.Method.parse("fixed_point:2").knob == "fixed_point:2"
    assert [reflect.fetches(reflect.Method.parse(k)) for k in ("classical", "box")] == [1, 1]
    assert reflect.fetches(reflect.Method("fixed_point", 2)) == 4
    assert reflect.fetches(reflect.Method("secant", 1)) == 4
    assert reflect.fetches(reflect.Method("robust", 2, 8)) == 11
    for bad in (("robust", 0, 8), ("classical", 1, 0), ("secant", 1, 4), ("fog", 0, 0)):
        with pytest.raises(ValueError):
            reflect.Method(*bad)  # type: ignore[arg-type]


@pytest.mark.gl
def test_the_glsl_twins_agree_with_the_jax_mirror_on_the_gpu(
    empty_room: geometry.CompiledScene,
) -> None:
    views = geometry.ViewSet("cube:o", tuple(geometry.cube_views(tuple(ORIGIN), 32)), empty_room)  # type: ignore[arg-type]
    cube = reflect.cube_map(geometry.gpu_set(views))
    s = _samples(empty_room, 0.6, count=1500)
    library = reflect.glsl_source([reflect.method_function(m) for m in reflect.METHODS])
    glsl = "#version 330 core\n" + library

    def v3(a: np.ndarray) -> str:
        return "vec3({}, {}, {})".format(*(repr(float(np.float32(t))) for t in a))

    low, high = v3(LOW - ORIGIN), v3(HIGH - ORIGIN)
    calls = {
        knob: reflect.method_call(
            reflect.Method.parse(knob), f"a - {v3(ORIGIN)}", "b", low, high, "sf_environment"
        )
        for knob in ("classical", "box", "fixed_point:2", "guarded:3", "secant:2", "robust:8x2")
    }
    assert calls["robust:8x2"].startswith("sf_reflect_robust(sf_environment, ")
    for knob, call in calls.items():
        gpu = reflect.run_reflection(glsl, call, cube, [s.x, s.r], knob.replace(":", "_"))
        mirror = reflect.evaluate(reflect.Method.parse(knob), cube, s, ORIGIN, ROOM)
        angle = reflect.angles_between(gpu[:, :3], mirror.direction)
        assert np.mean(angle > 1e-3) <= 1e-3, knob
        np.testing.assert_array_equal(np.rint(gpu[:, 3]).astype(int), mirror.code)


def test_maps_of_one_bucket_and_counts_of_one_method_share_a_compilation(
    empty_room: geometry.CompiledScene, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 27: a lookup compiled for a 40² map serves a 200² one (both padded to the
    256 bucket) and every count of its method (the counts are traced), and the padded
    map gives the same lookups, bit for bit, as the same compiled steps on the unpadded
    map."""
    from shadefit.reflect import _errors

    monkeypatch.setenv("SHADEFIT_CACHE", "off")  # every lookup computed, none read back

    assert [reflect.bucket(n) for n in (1, 16, 200, 256, 257, 600)] == [
        256,
        256,
        256,
        256,
        512,
        1024,
    ]
    origin = np.array([0.2, 1.1, -0.3])
    samples = reflect.sphere_samples(empty_room, origin, origin, 0.5, 300, 4, ROOM)
    cubes = {}
    for size in (40, 200):
        views = geometry.ViewSet(
            "cube:o", tuple(geometry.cube_views(tuple(origin), size)), empty_room
        )
        cubes[size] = reflect.cube_map(geometry.traced_set(views))
    for family in (("fixed_point:1", "fixed_point:3"), ("robust:4x1", "robust:16x3")):
        before = _errors._lookup._cache_size()
        found = {
            (k, n): reflect.evaluate(reflect.Method.parse(k), c, samples, origin, ROOM)
            for k in family
            for n, c in cubes.items()
        }
        assert _errors._lookup._cache_size() - before <= 1  # one program for the family
        assert not np.array_equal(found[family[0], 40].d, found[family[1], 40].d)
        assert not np.array_equal(found[family[0], 40].d, found[family[0], 200].d)
    method = reflect.Method.parse("fixed_point:3")
    pad = _errors.PAD
    x = np.repeat((samples.x - origin)[:1], pad, axis=0)
    r = np.repeat(samples.r[:1], pad, axis=0)
    x[: len(samples)], r[: len(samples)] = samples.x - origin, samples.r
    for cube in cubes.values():
        with float64():
            box = (jnp.asarray(ROOM[0] - origin), jnp.asarray(ROOM[1] - origin))
            plain, _ = _errors._lookup(
                method.name, _errors._counts(method), cube, jnp.asarray(x), jnp.asarray(r), box
            )
        n = len(samples)
        found_one = reflect.evaluate(method, cube, samples, origin, ROOM)
        np.testing.assert_array_equal(found_one.direction, np.asarray(plain.direction)[:n])
        np.testing.assert_array_equal(found_one.code, np.asarray(plain.code)[:n])


def _residual_np(cube: reflect.CubeMap, x: np.ndarray, r: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The residual ``1 − |p|/|p'|`` at ``d``, read from the map through ``fetch``."""
    p = x + r * d[:, None]
    with float64():
        stored = np.asarray(reflect.fetch(cube, jnp.asarray(p))[1])
    return 1.0 - np.linalg.norm(p, axis=1) / stored


@pytest.mark.parametrize("name", ["fixed_point", "secant"])
def test_each_count_is_one_more_step_of_the_one_before(
    empty_room: geometry.CompiledScene, name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The traced loops run exactly N steps: ``name:N+1``'s distance is one step of the
    update, computed here in NumPy from the map's residuals, after ``name:N``'s (and
    ``name:N−1``'s for the secant) — for every N the report's candidates use."""
    monkeypatch.setenv("SHADEFIT_CACHE", "off")
    samples = _samples(empty_room, 0.8, 500, 7)
    views = geometry.ViewSet("cube:o", tuple(geometry.cube_views(tuple(ORIGIN), 48)), empty_room)
    cube = reflect.cube_map(geometry.traced_set(views))
    x, r = samples.x - ORIGIN, samples.r
    d = {
        n: reflect.evaluate(reflect.Method(name, n), cube, samples, ORIGIN, ROOM).d
        for n in range(6)
    }
    with float64():
        radius = np.asarray(reflect.fetch(cube, jnp.asarray(r))[1])
    for n in range(1 if name == "fixed_point" else 2, 5):
        now = d[n]
        if name == "fixed_point":
            expected = np.maximum(now + radius * _residual_np(cube, x, r, now), 0.0)
        else:
            before, f_now = d[n - 1], _residual_np(cube, x, r, now)
            slope = f_now - _residual_np(cube, x, r, before)
            flat = np.abs(slope) < FLAT_SECANT
            step = now + (before - now) * f_now / np.where(flat, 1.0, slope)
            expected = np.maximum(np.where(flat, now, step), 0.0)
        np.testing.assert_allclose(d[n + 1], expected, rtol=1e-12, atol=1e-12, err_msg=f"{n}")
