"""The cube map's texels and their clusters (thesis III): texel solid angles against the
Van Oosterom–Strackee solid angle of each texel's quad, conservation of solid angle and
radiance, the vector area of a whole face, and the texture layout the shaders read."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shadefit import clustering, geometry

from . import WALLS

#: Agreement of two float64 evaluations of the same closed form.
CLOSE = 1e-12


@pytest.mark.parametrize("size", [1, 2, 7, 16])
def test_texel_solid_angles_are_the_quads_exact_solid_angles(size: int) -> None:
    """Each texel of the face z = 1 against Van Oosterom–Strackee of its corners, and
    the face against 4π/6."""
    omega = clustering.texel_solid_angles(size)
    edges = 2.0 * np.arange(size + 1) / size - 1.0
    for row in range(size):
        for column in range(size):
            x0, x1, y0, y1 = edges[column], edges[column + 1], edges[row], edges[row + 1]
            corners = [np.array(c) for c in ((x0, y0, 1), (x1, y0, 1), (x1, y1, 1), (x0, y1, 1))]
            exact = abs(float(geometry.quad_solid_angle(np.zeros(3), *corners)))
            assert omega[row, column] == pytest.approx(exact, rel=CLOSE)
    assert omega.sum() == pytest.approx(4 * math.pi / 6, rel=CLOSE)


def test_texel_solid_angles_reject_an_empty_face() -> None:
    with pytest.raises(ValueError, match="at least one texel"):
        clustering.texel_solid_angles(0)


@pytest.mark.parametrize("side", [1, 2, 4, 16])
def test_reduction_conserves_solid_angle_and_radiance(side: int) -> None:
    texels = clustering.box_texels(1.0, WALLS, 32)
    clusters = clustering.reduce(texels, side)
    assert clusters.lights == 6 * side * side
    assert float(np.sum(clusters.solid_angle)) == pytest.approx(4 * math.pi, rel=CLOSE)
    per_face = np.asarray(clusters.radiance).reshape(6, side * side, 3)
    np.testing.assert_allclose(
        per_face, np.broadcast_to(WALLS[:, None, :], per_face.shape), rtol=CLOSE
    )
    # every cluster's mean point lies on its wall, at its distance from o
    position = np.asarray(clusters.position).reshape(6, side * side, 3)
    for face in range(6):
        axis, sign = face // 2, (1.0 if face % 2 == 0 else -1.0)
        np.testing.assert_allclose(position[face, :, axis], sign, rtol=CLOSE)
    np.testing.assert_allclose(
        clusters.distance, np.linalg.norm(clusters.position, axis=1), rtol=CLOSE
    )


def test_a_whole_face_has_the_walls_vector_area() -> None:
    """One cluster a face: its vector area is the wall's, 2 × 2, facing the centre
    (texel areas from Δω r²/cos θ: second-order accurate in the texel size)."""
    clusters = clustering.reduce(clustering.box_texels(1.0, WALLS, 64), 1)
    for face in range(6):
        expected = np.zeros(3)
        expected[face // 2] = -4.0 if face % 2 == 0 else 4.0
        np.testing.assert_allclose(np.asarray(clusters.area)[face], expected, atol=2e-3)


def test_one_texel_a_cluster_is_the_texels_themselves() -> None:
    texels = clustering.box_texels(2.0, WALLS, 8)
    clusters = clustering.reduce(texels, 8)
    np.testing.assert_allclose(
        clusters.solid_angle, np.tile(clustering.texel_solid_angles(8).reshape(-1), 6), rtol=CLOSE
    )
    np.testing.assert_allclose(clusters.position, texels.position.reshape(-1, 3), rtol=CLOSE)


def test_texels_that_see_nothing_weigh_nothing() -> None:
    texels = clustering.box_texels(1.0, WALLS, 8)
    seen = texels.seen.copy()
    seen[0] = False  # the +x wall is open sky
    clusters = clustering.reduce(texels._replace(seen=seen), 2)
    assert np.all(np.asarray(clusters.solid_angle)[:4] == 0)
    assert np.all(np.isfinite(np.asarray(clusters.position)))
    np.testing.assert_allclose(np.asarray(clusters.position)[:4], 0.0)


@pytest.mark.parametrize("side", [0, 3, 65, True, 2.0])
def test_cluster_counts_are_checked(side: object) -> None:
    texels = clustering.box_texels(1.0, WALLS, 8)
    with pytest.raises(ValueError, match="clusters a"):
        clustering.reduce(texels, side)  # type: ignore[arg-type]


def test_the_texture_layout_round_trips() -> None:
    clusters = clustering.reduce(clustering.box_texels(1.0, WALLS, 16), 4)
    texture = clustering.clusters_texture(clusters, 4)
    assert texture.shape == (12, 24, 4)
    back = clustering.clusters_from_texture(texture, 4, np.zeros(3))
    for name in ("radiance", "solid_angle", "position", "distance", "area"):
        np.testing.assert_allclose(getattr(back, name), getattr(clusters, name), rtol=1e-6)
    # cluster (face 2, row 1, column 3) sits at x = 2·4 + 3, y = q·4 + 1
    k = 2 * 16 + 1 * 4 + 3
    assert texture[1, 11, 3] == pytest.approx(float(np.asarray(clusters.solid_angle)[k]), rel=1e-6)
    with pytest.raises(ValueError, match="are not 6"):
        clustering.clusters_texture(clusters, 2)
