"""The accelerated way of the float64 tracer (geometry/_tracer.py: Embree's candidate,
re-tested in float64 with its vertex neighbours) on meshes: against a brute-force NumPy
search over every triangle (a second algorithm, written here) and the facets' planes in
closed form; against the direct way ray for ray; its fallback when Embree misses; and
the issue's 100k-triangle room, rendered and interrupted by SIGTERM."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from shadefit import geometry
from shadefit.geometry import _tracer
from tests.conftest import SEED

#: Relative difference of two float64 distances along the same ray to one triangle.
T_TOLERANCE = 1e-12
#: Slack of the barycentric inside test of the NumPy search (float64 rounding).
INSIDE_SLACK = 1e-12


def _scene(tmp_path: Path, subdivisions: tuple[int, ...], resolution: str = "[64, 36]") -> Path:
    """A room with one icosphere mesh per entry of ``subdivisions`` (20·4^k triangles)."""
    import trimesh

    shapes = []
    places = ["[-0.8, 0.8, -0.5]", "[0.9, 0.6, 0.2]", "[0.2, 1.6, -1.1]"]
    for index, level in enumerate(subdivisions):
        radius = 0.6 if index == 0 else 0.35
        trimesh.creation.icosphere(subdivisions=level, radius=radius).export(
            tmp_path / f"ball{index}.obj"
        )
        shapes.append(
            f'[[shapes]]\nkind = "mesh"\nname = "ball{index}"\nfile = "ball{index}.obj"\n'
            f'surface = "clay"\ntransform = {{ translate = {places[index]} }}\n'
        )
    scene = tmp_path / "scene.toml"
    scene.write_text(
        textwrap.dedent(
            f"""\
            name = "meshes"
            effects = []
            [room]
            min = [-2, 0, -2]
            max = [2, 2.5, 2]
            surface = "walls"
            ceiling = "lamp"
            [surfaces.walls]
            kind = "diffuse"
            albedo = [0.7, 0.7, 0.7]
            [surfaces.walls.radiance]
            pattern = "checker"
            colours = [[0.2, 0.3, 0.4], [0.6, 0.5, 0.3]]
            size = 0.5
            [surfaces.lamp]
            kind = "emitter"
            radiance = {{ pattern = "constant", colour = [2, 2, 2] }}
            [surfaces.clay]
            kind = "diffuse"
            albedo = [0.5, 0.4, 0.3]
            [surfaces.clay.radiance]
            pattern = "grid"
            colours = [[0.4, 0.3, 0.2], [0.9, 0.9, 0.9]]
            spacing = 0.1
            width = 0.01
            [camera]
            position = [0, 1.2, 1.9]
            look_at = [0, 0.8, 0]
            resolution = {resolution}
            """
        )
        + "".join(shapes),
        encoding="utf-8",
    )
    return scene


def _arrays(scene: Path) -> geometry.SceneArrays:
    from shadefit.reports import load_scene

    room = load_scene(scene).geometry
    assert room is not None
    return geometry.scene_arrays(room.compile())


def _rays(count: int) -> tuple[np.ndarray, np.ndarray]:
    """Rays from points of the room outside the balls, in every direction."""
    rng = np.random.default_rng(SEED)
    origins = rng.uniform([-1.9, 0.1, -1.9], [1.9, 2.4, 1.9], (count, 3))
    centres = np.array([[-0.8, 0.8, -0.5], [0.9, 0.6, 0.2]])
    inside = np.min(np.linalg.norm(origins[:, None] - centres, axis=2), axis=1) < 0.7
    origins[inside] = [0.0, 2.2, 1.5]
    directions = rng.normal(size=(count, 3))
    return origins, directions / np.linalg.norm(directions, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def meshes(tmp_path_factory: pytest.TempPathFactory) -> geometry.SceneArrays:
    arrays = _arrays(_scene(tmp_path_factory.mktemp("meshes"), (4, 3)))  # 5120 + 1280
    assert _tracer.accelerated(arrays)
    return arrays


def _numpy_closest(
    triangles: np.ndarray, o: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every ray against every triangle by the plane and edge-function test (not
    Möller–Trumbore), in NumPy: the closest distance and triangle, −1 for none."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    n = np.cross(b - a, c - a)
    best = np.full(len(o), np.inf)
    index = np.full(len(o), -1)
    for i, ray in enumerate(o):
        facing = d[i] @ n.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.einsum("mk,mk->m", n, a - ray) / facing
        p = ray + t[:, None] * d[i]
        inside = np.ones(len(t), bool)
        for u, v in ((a, b), (b, c), (c, a)):  # each edge function has the normal's sign
            area = np.einsum("mk,mk->m", np.cross(v - u, p - u), n)
            inside &= area >= -INSIDE_SLACK * np.einsum("mk,mk->m", n, n)
        t = np.where(inside & (facing != 0) & (t >= 0), t, np.inf)
        if np.isfinite(t.min()):
            best[i], index[i] = t.min(), int(np.argmin(t))
    return best, index


def test_vertex_neighbours_of_a_small_soup() -> None:
    """Two triangles sharing an edge, a third sharing one corner with the second, a
    fourth apart: each row lists itself and those that share a vertex, ascending."""
    soup = np.array(
        [
            [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
            [[1, 0, 0], [1, 1, 0], [0, 1, 0]],
            [[1, 1, 0], [2, 1, 0], [2, 2, 0]],
            [[5, 5, 5], [6, 5, 5], [5, 6, 5]],
        ],
        dtype=float,
    )
    table = _tracer.vertex_neighbours(soup)
    assert table.tolist() == [[0, 1, -1], [0, 1, 2], [1, 2, -1], [3, -1, -1]]
    assert _tracer.vertex_neighbours(soup, limit=1).shape[1] == 2  # bounded


def test_accelerated_hits_are_the_closest_of_every_triangle(
    meshes: geometry.SceneArrays,
) -> None:
    """Against an own brute-force search in NumPy (every triangle, edge functions) on
    300 rays; the distance against the hit facet's plane in closed form on all."""
    o, d = _rays(20_000)
    hit = geometry.trace(meshes, o, d)
    triangles = np.asarray(meshes.triangles)
    assert np.all(hit.primitive >= 0) and np.all(hit.primitive < len(triangles))
    a, b, c = (triangles[hit.primitive, k] for k in range(3))
    n = np.cross(b - a, c - a)
    plane = np.einsum("nk,nk->n", n, a - o) / np.einsum("nk,nk->n", n, d)
    np.testing.assert_allclose(hit.t, plane, rtol=T_TOLERANCE, atol=T_TOLERANCE)
    t, index = _numpy_closest(triangles, o[:300], d[:300])
    np.testing.assert_allclose(hit.t[:300], t, rtol=T_TOLERANCE)
    other = hit.primitive[:300] != index  # only a tie on a shared edge may name another
    np.testing.assert_allclose(hit.t[:300][other], t[other], rtol=T_TOLERANCE)


def test_the_accelerated_way_agrees_with_the_direct_way(
    meshes: geometry.SceneArrays, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ray for ray, hits and shadow queries: the same triangle (or an equally near one),
    shape, normal, surface coordinates and radiance."""
    o, d = _rays(4000)
    fast = geometry.trace(meshes, o, d)
    t_max = np.random.default_rng(SEED).uniform(0.1, 3.0, len(o))
    shadow = geometry.occluded(meshes, o, d, t_max)
    monkeypatch.setattr(_tracer, "DIRECT_TRIANGLES", 10**9)
    assert not _tracer.accelerated(meshes)
    slow = geometry.trace(meshes, o, d)
    np.testing.assert_allclose(fast.t, slow.t, rtol=T_TOLERANCE)
    same = fast.primitive == slow.primitive
    assert same.mean() > 0.999
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_allclose(np.asarray(a)[same], np.asarray(b)[same], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(fast.shape, slow.shape)
    np.testing.assert_array_equal(shadow, geometry.occluded(meshes, o, d, t_max))


def test_a_ray_embree_misses_is_traced_directly(
    meshes: geometry.SceneArrays, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Where Embree names no triangle (a crack in float32), every primitive is tested:
    an Embree that misses everything still gives the direct way's hits."""
    o, d = _rays(600)
    expected = geometry.trace(meshes, o, d)
    built = _tracer._built(meshes)

    class Blind:
        def primitives(self, origins: np.ndarray, directions: np.ndarray, t_min: float) -> object:
            return np.full_like(built.tracer.primitives(origins, directions, t_min), -1)

    monkeypatch.setitem(_tracer._BUILT, id(meshes.triangles), built._replace(tracer=Blind()))
    blind = geometry.trace(meshes, o, d)
    np.testing.assert_allclose(blind.t, expected.t, rtol=T_TOLERANCE)
    np.testing.assert_array_equal(blind.shape, expected.shape)


def test_batches_are_bounded_by_their_work() -> None:
    """A batch holds at most BATCH_WORK ray–primitive tests (or the fewest rays), a power
    of two; the default room keeps the largest batch."""
    from shadefit.reports import load_scene

    room = load_scene().geometry
    assert room is not None
    default = geometry.scene_arrays(room.compile())
    assert _tracer.batch_size(default) == _tracer.BATCH
    for primitives in (1, 100, 2048, 10**5):
        rays = _tracer._rays_per_batch(primitives)
        assert rays & (rays - 1) == 0 and _tracer.MIN_BATCH <= rays <= _tracer.BATCH
        assert rays * primitives <= _tracer.BATCH_WORK or rays == _tracer.MIN_BATCH


@pytest.mark.slow
def test_a_room_of_100k_triangles_renders_and_stops_on_sigterm(tmp_path: Path) -> None:
    """The speed issue's mesh scene (icospheres of 81,920 and 20,480 triangles):
    ``shadefit render`` traces and checks it; a SIGTERM in the middle of a larger view's
    trace ends the run with 143 and leaves no output (it held the thread for minutes
    before the tracer was accelerated and its batches bounded)."""
    import time

    env = {**os.environ, "SHADEFIT_CACHE": "off"}
    scene = _scene(tmp_path, (6, 5), resolution="[480, 270]")
    out = tmp_path / "render"
    command = [sys.executable, "-m", "shadefit", "render", str(scene), "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "0 mismatched" in done.stdout
    big = _scene(tmp_path, (6, 5), resolution="[3840, 2160]")  # 8.3 M rays: a long trace
    process = subprocess.Popen(
        [*command[:4], str(big), "--out", str(tmp_path / "big")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    time.sleep(8)  # imports, the scene, the first batches
    assert process.poll() is None
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143, err
    assert "terminated" in err and not (tmp_path / "big").exists()
