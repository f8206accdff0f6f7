"""Tests of thesis III. ``WALLS``: the constant RGB radiance of the six walls (+x, −x,
+y, −y, +z, −z) of the box the closed-form tests share; :func:`numpy_solid_angle`: the
sums' second implementation of the solid angle."""

import numpy as np

WALLS = np.array(
    [
        [1.0, 0.9, 0.8],
        [0.2, 0.25, 0.3],
        [0.9, 0.9, 1.0],
        [0.3, 0.25, 0.2],
        [0.6, 0.6, 0.6],
        [0.1, 0.1, 0.1],
    ]
)


def numpy_solid_angle(p: np.ndarray, quad: np.ndarray) -> np.ndarray:
    """Van Oosterom and Strackee in numpy, for (N, 3) points and (K, 4, 3) quads."""

    def triangle(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        ra, rb, rc = (v[None] - p[:, None] for v in (a, b, c))
        la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (ra, rb, rc))
        top = np.einsum("nkc,nkc->nk", ra, np.cross(rb, rc))
        bottom = (
            la * lb * lc
            + np.einsum("nkc,nkc->nk", ra, rb) * lc
            + np.einsum("nkc,nkc->nk", ra, rc) * lb
            + np.einsum("nkc,nkc->nk", rb, rc) * la
        )
        return 2 * np.arctan2(top, bottom)

    v0, v1, v2, v3 = (quad[:, i] for i in range(4))
    return np.abs(triangle(v0, v1, v2) + triangle(v0, v2, v3))
