"""The conventions a user needs to read the outputs (docs/scenes.md "Reading the
outputs"), each pinned by a test: the shape ids, the row order of images, the surface
coordinates of the room's faces, what τ compares, and the stride of a receiver's
points."""

from __future__ import annotations

import numpy as np
import pytest

from shadefit import geometry, glrun, vpl
from shadefit.fresnel import float64
from shadefit.reports import load_scene
from shadefit.reports._clustering_effect import _camera_points

#: The room of the shipped scene, as docs/scenes.md gives it.
LOW, HIGH = np.array([-2.5, 0.0, -2.25]), np.array([2.5, 3.0, 2.25])


@pytest.fixture(scope="module")
def shipped() -> geometry.SceneGeometry:
    scene = load_scene().geometry
    assert scene is not None
    return scene


def test_the_ids_are_the_room_faces_then_the_shapes_in_file_order(
    shipped: geometry.SceneGeometry,
) -> None:
    compiled = shipped.compile()
    faces = ("left", "right", "floor", "ceiling", "back", "front")
    assert compiled.shape_names[:6] == tuple(f"room.{f}" for f in faces)
    assert compiled.shape_names[6:] == tuple(s.name for s in shipped.shapes)
    # Where each face is: x min, x max, y min, y max, z min, z max (EXR id = index + 1).
    centre = (LOW + HIGH) / 2
    axes = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1.0]])
    empty = compiled.without(np.arange(len(compiled.shape_names)) >= 6)
    hit = geometry.trace(empty, centre, axes)
    np.testing.assert_array_equal(hit.shape, np.arange(6))


def test_surface_coordinates_on_the_room_faces(shipped: geometry.SceneGeometry) -> None:
    """u along axis (a + 1) mod 3 and v along (a + 2) mod 3 of a face across axis a, in
    metres from the room's min corner; on the max faces (right, ceiling, front) v runs
    down from the max side."""
    compiled = shipped.compile()
    empty = compiled.without(np.arange(len(compiled.shape_names)) >= 6)
    rng = np.random.default_rng(7)
    for index in range(6):
        axis, side = index // 2, index % 2
        a, b = (axis + 1) % 3, (axis + 2) % 3
        point = LOW + rng.uniform(0.1, 0.9, size=(64, 3)) * (HIGH - LOW)
        point[:, axis] = (LOW if side == 0 else HIGH)[axis]
        origin = (LOW + HIGH) / 2
        hit = geometry.trace(empty, origin, point - origin)
        assert np.all(hit.shape == index)
        u = point[:, a] - LOW[a]
        v = point[:, b] - LOW[b] if side == 0 else HIGH[b] - point[:, b]
        np.testing.assert_allclose(hit.uv, np.stack([u, v], axis=1), atol=1e-9)


def test_image_row_zero_is_the_bottom_and_pixel_indices_are_row_major(
    shipped: geometry.SceneGeometry,
) -> None:
    """Every image and NPZ ``pixel`` index: row 0 at the bottom, index = row·width + col
    (the EXR files are written top row first)."""
    assert shipped.camera is not None
    view = geometry.camera_view(shipped.camera, (40, 30))
    directions = view.directions()
    up = np.asarray(shipped.camera.basis()[1])
    assert directions[0, 20] @ up < 0 < directions[-1, 20] @ up  # row 0 looks down
    image = geometry.traced_images(shipped.compile(), view)
    pixel, _, x, _, _ = _camera_points(image, np.asarray(view.eye), 6)  # the gold ball
    row, col = np.divmod(pixel, 40)
    np.testing.assert_array_equal(x, image.position[row, col])


def test_a_receivers_points_are_on_the_finest_stride_within_the_bound() -> None:
    rng = np.random.default_rng(3)
    shape = np.where(rng.uniform(size=(90, 120)) < 0.6, 4, -1).astype(np.int32)
    zeros = np.zeros((90, 120, 3))
    image = geometry.Images(zeros, zeros[..., 0], zeros + 0.5, zeros + 1.0, zeros[..., :2], shape)
    pixel, stride, *_ = _camera_points(image, np.array([0.0, 0.0, 5.0]), 4)
    mask = shape == 4
    assert len(pixel) == np.count_nonzero(mask[::stride, ::stride]) <= 192
    assert np.count_nonzero(mask[:: stride - 1, :: stride - 1]) > 192  # one finer is over


@pytest.mark.gl
def test_tau_compares_the_mean_of_the_rgb_channels() -> None:
    """A pair is marked when the mean of its contribution's channels exceeds τ times the
    mean of the pixel's total's (not the largest channel, not luminance)."""
    c = np.array([[3.0, 0.0, 0.0], [0.95, 0.95, 0.95], [2.5, 0.1, 0.1], [0.0, 0.0, 2.71]])
    total = np.ones_like(c)
    tau = 0.9
    library = vpl.glsl_source(["sf_vpl_marked"])
    out = glrun.evaluate(
        library,
        {"m": "vec3(sf_vpl_marked(vec3(cr, cg, cb), vec3(tr, tg, tb), 0.9) ? 1.0 : 0.0)"},
        {
            "cr": c[:, 0],
            "cg": c[:, 1],
            "cb": c[:, 2],
            "tr": total[:, 0],
            "tg": total[:, 1],
            "tb": total[:, 2],
        },
    )["m"][:, 0]
    with float64():
        expected = c.mean(axis=1) > tau * total.mean(axis=1)
    np.testing.assert_array_equal(out == 1.0, expected)
    assert list(expected) == [True, True, False, True]
