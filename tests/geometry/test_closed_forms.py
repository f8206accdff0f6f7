"""Solid angles and polygon irradiance against values known in closed form and against
direct numerical integration over the surface (scipy's adaptive quadrature): a second
algorithm, independent of Van Oosterom–Strackee and of Lambert's formula."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from shadefit import geometry
from shadefit.fresnel import float64
from tests.conftest import SEED

#: Van Oosterom–Strackee and Lambert against quadrature of the defining integral.
QUADRATURE_TOLERANCE = 1e-8


def _solid_angle(
    point: np.ndarray, corner: np.ndarray, eu: np.ndarray, ev: np.ndarray, triangle: bool
) -> float:
    """∫ n·(y − p) / |y − p|³ dA over the parallelogram (or its first triangle), with
    n = eu × ev: negative seen from the side n points to, as the triple product is."""
    normal = np.cross(eu, ev)

    def integrand(v: float, u: float) -> float:
        r = corner + u * eu + v * ev - point
        return float(np.dot(normal, r) / np.linalg.norm(r) ** 3)

    upper = (lambda u: 1 - u) if triangle else (lambda u: 1.0)
    value, _ = integrate.dblquad(integrand, 0, 1, 0, upper, epsabs=1e-12, epsrel=1e-11)
    return value


def test_known_solid_angles() -> None:
    with float64():
        octant = geometry.triangle_solid_angle(
            np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0])
        )
        face = geometry.quad_solid_angle(
            np.zeros(3),
            *(np.array(v, float) for v in ([1, -1, -1], [1, 1, -1], [1, 1, 1], [1, -1, 1])),
        )
        degenerate = geometry.triangle_solid_angle(
            np.zeros(3), np.array([1.0, 0, 0]), np.array([2.0, 0, 0]), np.array([3.0, 0, 0])
        )
    assert abs(float(octant) - np.pi / 2) < 1e-15  # one eighth of the sphere
    assert abs(abs(float(face)) - 2 * np.pi / 3) < 1e-14  # one sixth of it
    assert float(degenerate) == 0.0


@pytest.mark.parametrize("triangle", [True, False])
def test_solid_angles_against_quadrature(triangle: bool) -> None:
    rng = np.random.default_rng(SEED)
    for _ in range(6):
        corner, eu, ev = rng.normal(size=(3, 3))
        point = rng.normal(size=3) * 0.5 + corner + 2 * np.cross(eu, ev)  # off the plane
        with float64():
            if triangle:
                ours = geometry.triangle_solid_angle(point, corner, corner + eu, corner + ev)
            else:
                ours = geometry.quad_solid_angle(
                    point, corner, corner + eu, corner + eu + ev, corner + ev
                )
        reference = _solid_angle(point, corner, eu, ev, triangle)
        assert abs(float(ours) - reference) < QUADRATURE_TOLERANCE, (ours, reference)


def test_solid_angle_works_batched_under_jit() -> None:
    import jax

    rng = np.random.default_rng(SEED)
    points = rng.normal(size=(64, 3)) + np.array([0, 0, 3.0])
    a, b, c = np.array([0, 0, 0.0]), np.array([1, 0, 0.0]), np.array([0, 1, 0.0])
    with float64():
        batched = np.asarray(jax.jit(geometry.triangle_solid_angle)(points, a, b, c))
        one_by_one = [float(geometry.triangle_solid_angle(p, a, b, c)) for p in points]
    assert np.allclose(batched, one_by_one, rtol=0, atol=1e-15)


def _irradiance(
    point: np.ndarray, normal: np.ndarray, corner: np.ndarray, eu: np.ndarray, ev: np.ndarray
) -> float:
    """∫ max(cos θ_x, 0) cos θ_y / r² dA over the rectangle: E for unit radiance."""
    face = np.cross(eu, ev)
    area = np.linalg.norm(face)
    face = face / area

    def integrand(v: float, u: float) -> float:
        r = corner + u * eu + v * ev - point
        distance = np.linalg.norm(r)
        cos_x = max(np.dot(normal, r) / distance, 0.0)
        cos_y = abs(np.dot(face, r)) / distance
        return float(area * cos_x * cos_y / distance**2)

    value, _ = integrate.dblquad(integrand, 0, 1, 0, 1, epsabs=1e-12, epsrel=1e-10)
    return value


@pytest.mark.parametrize(
    ("point", "normal"),
    [
        ([0.3, 0.2, -1.0], [0.0, 0.0, 1.0]),  # facing the rectangle
        ([0.3, 0.2, -1.0], [0.6, 0.0, 0.8]),  # tilted
        ([1.4, 0.5, -0.2], [0.0, 1.0, 0.0]),  # the rectangle crosses its horizon: clipped
    ],
)
def test_polygon_irradiance_against_quadrature(point: list[float], normal: list[float]) -> None:
    corner, eu, ev = np.array([0.0, 0, 0]), np.array([2.0, 0, 0]), np.array([0, 1.5, 0.0])
    x, n = np.array(point), np.array(normal)
    ours = geometry.polygon_irradiance(x, n, [corner, corner + eu, corner + eu + ev, corner + ev])
    assert abs(ours - _irradiance(x, n, corner, eu, ev)) < QUADRATURE_TOLERANCE


def test_irradiance_under_a_huge_emitter_is_pi_radiance() -> None:
    """A receiver under an emitting plane that fills its hemisphere: E = π L."""
    big = 1e6
    square = [[-big, -big, 1.0], [big, -big, 1.0], [big, big, 1.0], [-big, big, 1.0]]
    value = geometry.polygon_irradiance([0, 0, 0], [0, 0, 1], square, radiance=2.0)
    assert abs(value - 2 * np.pi) < 1e-5
    assert geometry.polygon_irradiance([0, 0, 2], [0, 0, 1], square) == 0.0  # behind it


def _mp_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> object:
    """Van Oosterom–Strackee at 40 digits, from the float64 inputs taken exactly."""
    import mpmath

    with mpmath.workdps(40):
        ra, rb, rc = (
            [mpmath.mpf(float(v)) - mpmath.mpf(float(q)) for v, q in zip(u, p, strict=True)]
            for u in (a, b, c)
        )
        dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2]  # noqa: E731
        cross = [
            rb[1] * rc[2] - rb[2] * rc[1],
            rb[2] * rc[0] - rb[0] * rc[2],
            rb[0] * rc[1] - rb[1] * rc[0],
        ]
        la, lb, lc = (mpmath.sqrt(dot(u, u)) for u in (ra, rb, rc))
        denominator = la * lb * lc + dot(ra, rb) * lc + dot(ra, rc) * lb + dot(rb, rc) * la
        return 2 * mpmath.atan2(dot(ra, cross), denominator)


#: The quad's solid angle (one atan2 of the two half angles' product) against mpmath at
#: 40 digits, relative: seen from nearby (near a hemisphere), afar (1e-8 sr) and between;
#: from afar the formula's float64 conditioning (about distance² ulps, as with two atan2)
#: bounds it instead.
QUAD_MPMATH_TOLERANCE = 1e-12
QUAD_CONDITIONING = 1e-15
#: The six faces' sum against 4π (the faces seen edge-on from 1e-4 off them lose digits).
CUBE_TOLERANCE = 2e-11


@pytest.mark.parametrize("distance", [1e-3, 0.3, 3.0, 1e4])
def test_convex_quad_solid_angles_against_mpmath(distance: float) -> None:
    """Random convex planar quads (four points on an ellipse, in order, at random
    angles), both orientations, seen from off their plane at ``distance`` times their
    size: the two triangles' half angles summed by one atan2 equal mpmath's sum of two."""
    rng = np.random.default_rng(SEED)
    for _ in range(20):
        centre = rng.normal(size=3)
        eu, ev = rng.normal(size=(2, 3))
        angles = np.sort(rng.uniform(0, 2 * np.pi, 4))
        if rng.random() < 0.5:
            angles = angles[::-1]  # the other orientation
        quad = [centre + np.cos(t) * eu + np.sin(t) * ev for t in angles]
        normal = np.cross(eu, ev)
        normal /= np.linalg.norm(normal)
        inside = centre + 0.2 * (rng.random() * eu + rng.random() * ev)
        point = inside + distance * np.linalg.norm(eu) * normal * rng.choice([-1.0, 1.0])
        with float64():
            ours = float(geometry.quad_solid_angle(point, *quad))
        reference = float(
            _mp_triangle(point, quad[0], quad[1], quad[2])  # type: ignore[arg-type]
            + _mp_triangle(point, quad[0], quad[2], quad[3])  # type: ignore[operator]
        )
        tolerance = max(QUAD_MPMATH_TOLERANCE, QUAD_CONDITIONING * distance**2)
        assert abs(ours - reference) <= tolerance * abs(reference), (ours, reference)


def test_a_cube_seen_from_inside_subtends_the_sphere() -> None:
    """Closed form: the six faces of a box seen from any point inside add up to 4π (a
    face nearly a hemisphere from a point 1e-4 from it, its neighbours nearly edge-on)."""
    rng = np.random.default_rng(SEED)
    low, high = np.array([-1.0, -2.0, -0.5]), np.array([2.0, 1.0, 0.5])
    corners = np.array([[high[i] if (k >> i) & 1 else low[i] for i in range(3)] for k in range(8)])
    faces = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    points = low + (high - low) * rng.random((200, 3))
    near = np.array([[1e-4, 0.5, 0.5], [0.5, 1 - 1e-4, 0.5], [0.3, 0.2, 1e-4], [1e-4] * 3])
    points[:4] = low + (high - low) * near
    with float64():
        total = sum(
            np.abs(np.asarray(geometry.quad_solid_angle(points, *(corners[i] for i in f))))
            for f in faces
        )
    np.testing.assert_allclose(total, 4 * np.pi, rtol=0, atol=CUBE_TOLERANCE)
