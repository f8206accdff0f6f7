"""A block of thesis IV's (pixel, VPL) pairs laid out ``(VPLs, pixels)``: every pair's
unoccluded contribution (:func:`pair_contributions`, broadcast: no per-pair gathers),
whether it is non-zero, and whether its shadow ray reaches the VPL; and the per-pixel
sums of any subset of it. Full visibility (every pair) and the candidate sweep (the
subsets each setting traces) are sums over such blocks.

A pixel's pairs are added in VPL order from zero, whether the block is summed whole
(masked, along the VPL axis) or its taken pairs gathered and added by ``np.bincount``:
the sums :func:`render` forms over its pixel-major pair lists, to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._gather import GBuffer, pair_contributions
from ._paths import Vpls
from ._scene import VplScene
from ._visibility import Visibility, shadow_rays

__all__ = ["PairBlock"]

F64 = NDArray[np.float64]
#: Above this share of a block's pairs, :meth:`PairBlock.add` sums the whole block
#: masked; below, it gathers the taken pairs (the same sums, faster for few).
_DENSE = 0.25


@dataclass(frozen=True)
class PairBlock:
    """Pairs of some VPLs (rows) and pixels (columns): contributions ``(V, P, 3)``,
    whether each is non-zero, whether its VPL is seen (False where it is zero: no ray)."""

    c: F64
    live: NDArray[np.bool_]
    seen: NDArray[np.bool_]

    @classmethod
    def of(
        cls,
        scene: VplScene,
        gbuffer: GBuffer,
        vpls: Vpls,
        columns: NDArray[np.int64],
        pixels: NDArray[np.int64],
        epsilon: float,
        visibility: Visibility | None = None,
        keys: NDArray[np.int64] | None = None,
    ) -> PairBlock:
        """The pairs of ``vpls``' VPLs ``columns`` and the G-buffer's ``pixels``, their
        shadow rays traced, or read from ``visibility`` (where its VPL indices are
        ``keys``, the columns themselves when not given) and traced only where it has
        none."""
        v = np.asarray(columns, np.int64)
        c = pair_contributions(
            gbuffer.position[pixels][None],
            gbuffer.normal[pixels][None],
            gbuffer.albedo[pixels][None],
            vpls.position[v][:, None],
            vpls.normal[v][:, None],
            vpls.power[v][:, None],
            epsilon,
        )
        live = (c[..., 0] > 0) | (c[..., 1] > 0) | (c[..., 2] > 0)  # max(c) > 0, faster
        if visibility is not None:
            seen = visibility.block(scene, pixels, v if keys is None else keys, live)
        else:
            slot, pixel = np.nonzero(live)
            seen = np.zeros(live.shape, bool)
            seen[slot, pixel] = shadow_rays(
                scene, gbuffer.position[pixels[pixel]], vpls.position[v[slot]]
            )
        return cls(c, live, seen)

    def add(
        self,
        visible: F64,
        tested: F64,
        traced: NDArray[np.int64],
        take: NDArray[np.bool_],
        weight: float = 1.0,
    ) -> None:
        """Add the taken non-zero pairs (times ``weight``) to their pixels' sums (one
        row per pixel of the block): the seen ones to ``visible``, all to ``tested``, a
        ray each to ``traced``."""
        take = take & self.live
        taken = int(np.count_nonzero(take))
        if taken == 0:
            return
        if taken > _DENSE * take.size:
            c = self.c * weight if weight != 1.0 else self.c
            visible += (c * (take & self.seen)[..., None]).sum(axis=0)
            tested += (c * take[..., None]).sum(axis=0)
            traced += take.sum(axis=0)
            return
        slot, pixel = np.nonzero(take)
        c = self.c[slot, pixel] * weight
        seen = self.seen[slot, pixel]
        count = len(traced)
        for channel in range(3):
            visible[:, channel] += np.bincount(pixel[seen], c[seen, channel], minlength=count)
            tested[:, channel] += np.bincount(pixel, c[:, channel], minlength=count)
        traced += np.bincount(pixel, minlength=count)
