"""The GPU renders (glrun, float32) against the exact tracer (float64): the default
room's camera G-buffer and its cube maps, per pixel centre; the cube map written into a
``texture_cube`` and sampled back by direction (seamless across faces); storage-buffer
inputs of thousands of elements."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from shadefit import geometry, glrun
from shadefit.glrun._render import render_fullscreen
from shadefit.reports import load_scene

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def small_room() -> geometry.SceneGeometry:
    """The default scene at a fraction of its resolutions (the run checks the full)."""
    scene = load_scene().geometry
    assert scene is not None and scene.camera is not None
    camera = dataclasses.replace(scene.camera, resolution=(192, 108))
    points = tuple(dataclasses.replace(p, cube_size=48) for p in scene.points)
    return dataclasses.replace(scene, camera=camera, points=points)


def _compare(
    views: geometry.ViewSet,
) -> tuple[list[geometry.Images], list[geometry.Images], dict[str, float | int]]:
    traced, gpu = geometry.traced_set(views), geometry.gpu_set(views)
    corners = geometry.corner_hits(views.scene, views.views)
    parts = [
        geometry.compare_images(views.scene, v, t, g, c)
        for v, t, g, c in zip(views.views, traced, gpu, corners, strict=True)
    ]
    return traced, gpu, geometry.summarise(parts)


def test_camera_gbuffer_agrees_with_the_tracer(
    gl: glrun.GLContext, small_room: geometry.SceneGeometry
) -> None:
    compiled = small_room.compile()
    views = geometry.view_set(small_room, compiled, "camera")
    traced, gpu, summary = _compare(views)
    assert summary["distance_error"] <= geometry.DISTANCE_TOLERANCE
    assert summary["radiance_error"] <= geometry.RADIANCE_TOLERANCE
    assert summary["normal_error"] <= geometry.NORMAL_TOLERANCE
    assert summary["edge_fraction"] <= geometry.EDGE_LIMIT
    assert summary["mismatch_fraction"] <= geometry.MISMATCH_LIMIT
    # The integer target: every shape the tracer sees is drawn, the spheres round.
    t, g = traced[0], gpu[0]
    assert set(np.unique(g.shape)) == set(np.unique(t.shape))
    assert (g.shape == t.shape).mean() > 0.99
    # Every metal ball is in view and is an exact sphere on the GPU (an impostor).
    balls = [compiled.shape_names.index(s.name) for s in small_room.shapes if s.kind == "sphere"]
    for ball in balls:
        assert np.any(g.shape == ball)


@pytest.mark.parametrize("point", ["centre", "gold"])
def test_cube_maps_agree_with_the_tracer(
    gl: glrun.GLContext, small_room: geometry.SceneGeometry, point: str
) -> None:
    compiled = small_room.compile()
    views = geometry.view_set(small_room, compiled, f"cube:{point}")
    _traced, gpu, summary = _compare(views)
    assert summary["pixels"] == 6 * 48 * 48
    for key, limit in (
        ("distance_error", geometry.DISTANCE_TOLERANCE),
        ("radiance_error", geometry.RADIANCE_TOLERANCE),
        ("normal_error", geometry.NORMAL_TOLERANCE),
        ("edge_fraction", geometry.EDGE_LIMIT),
        ("mismatch_fraction", geometry.MISMATCH_LIMIT),
    ):
        assert summary[key] <= limit, (key, summary[key])
    # Metals are left out of cube maps; the room closes every direction.
    metals = {i for i, metal in enumerate(compiled.reflector) if metal}
    assert metals
    for image in gpu:
        assert not metals & set(np.unique(image.shape).tolist())
        assert np.all(image.shape >= 0) and np.all(np.isfinite(image.distance))


_SAMPLE = """#version 330 core
uniform samplerCube cube;
uniform sampler2D directions;
in vec2 uv;
out vec4 colour;
void main() {
    colour = texture(cube, texelFetch(directions, ivec2(gl_FragCoord.xy), 0).xyz);
}
"""


def test_a_cube_map_samples_back_by_direction(
    gl: glrun.GLContext, small_room: geometry.SceneGeometry
) -> None:
    compiled = small_room.compile()
    views = geometry.view_set(small_room, compiled, "cube:centre")
    faces = np.stack(
        [
            np.concatenate([g.radiance, g.distance[..., None]], axis=-1)
            for g in geometry.gpu_set(views)
        ]
    ).astype(np.float32)
    n = faces.shape[1]
    directions = geometry.cube_directions(n)  # (6, n, n, 3): GL's convention, per texel centre
    rows = directions.reshape(6 * n, n, 3)
    sampled = render_fullscreen(
        _SAMPLE, (n, 6 * n), textures={"directions": rows}, cubes={"cube": faces}
    )
    np.testing.assert_array_equal(sampled.reshape(6, n, n, 4), faces)


def test_cube_filtering_is_seamless_across_faces(gl: glrun.GLContext) -> None:
    """A direction on the edge between +X and +Z, filtered bilinearly, blends both faces
    (each face a constant: its index): 2, not 0 or 4 as a clamped face would give.
    (llvmpipe filters cube maps seamlessly even without GL_TEXTURE_CUBE_MAP_SEAMLESS,
    which glrun enables for the drivers that need it; this checks the result.)"""
    n = 8
    faces = np.broadcast_to(
        np.arange(6, dtype=np.float32)[:, None, None, None], (6, n, n, 4)
    ).copy()
    edge = np.array([[[1.0, 0.1, 1.0]]], dtype=np.float32)
    sampled = render_fullscreen(
        _SAMPLE, (1, 1), textures={"directions": edge}, cubes={"cube": faces}, linear=True
    )
    np.testing.assert_allclose(sampled[0, 0], 2.0, atol=1e-3)


_STORAGE = """#version 450 core
layout(std430, binding = 0) readonly buffer Weights { vec4 weights[]; };
in vec2 uv;
out vec4 colour;
uniform int count;
void main() {
    vec4 sum = vec4(0.0);
    for (int i = 0; i < count; ++i) sum += weights[i] * float(i % 7);
    colour = sum;
}
"""


def test_storage_buffers_carry_thousands_of_elements(gl: glrun.GLContext) -> None:
    count = 5000
    weights = np.random.default_rng(7).uniform(0, 1e-3, (count, 4)).astype(np.float32)
    out = render_fullscreen(_STORAGE, (2, 1), uniforms={"count": count}, storage={0: weights})
    expected = (weights.astype(np.float64) * (np.arange(count) % 7)[:, None]).sum(axis=0)
    np.testing.assert_allclose(out[0, 0], expected, rtol=1e-4)
