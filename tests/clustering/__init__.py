"""Tests of thesis III. ``WALLS``: the constant RGB radiance of the six walls (+x, −x,
+y, −y, +z, −z) of the box the closed-form tests share."""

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
