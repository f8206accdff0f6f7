"""Shadow rays of thesis IV kept per (pixel, VPL) pair, so that a candidate sweep reads
what full visibility traced instead of tracing it again (DESIGN.md "IV.").

A shadow ray runs from a pixel's point ``x`` to a VPL's position ``y`` and stops
:data:`RAY_OFFSET` of the scene's size short of each end; whether it is blocked depends on
``x`` and ``y`` alone, not on the VPL's power or normal, nor on τ, ε or the mode. The VPL
sets of a run are prefixes of one shot (:meth:`Vpls.first`), so the pairs of every set
are pairs of the largest: one :class:`Visibility` of the largest set answers them all. A
pair it does not hold is traced when asked for and then kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._gather import GBuffer
from ._paths import RAY_OFFSET, Vpls
from ._scene import VplScene

__all__ = ["MAX_VISIBILITY_PAIRS", "Visibility", "shadow_rays"]

F64 = NDArray[np.float64]
#: (pixel, VPL) pairs at most in one table (one byte a pair: 128 MiB).
MAX_VISIBILITY_PAIRS = 1 << 27
_UNKNOWN, _BLOCKED, _SEEN = 0, 1, 2


def shadow_rays(scene: VplScene, x: F64, y: F64) -> NDArray[np.bool_]:
    """Whether each ``y`` ``(N, 3)`` is visible from its ``x`` ``(N, 3)``: an Embree
    shadow ray that starts and stops :data:`RAY_OFFSET` of the scene's size off each end."""
    offset = RAY_OFFSET * scene.scale
    w = y - x
    d = np.linalg.norm(w, axis=1)
    return ~np.asarray(scene.tracer.occluded(x, w / d[:, None], d - offset, t_min=offset))


@dataclass
class Visibility:
    """The shadow rays traced so far between a G-buffer's pixels and a VPL set's
    positions (:meth:`of`): per pair unknown, blocked or seen, a row per VPL; ``traced``
    counts the rays this table has traced itself."""

    position: F64  # (P, 3): the G-buffer's points
    vpl_position: F64  # (N, 3): the VPLs', in the set's order
    state: NDArray[np.int8]  # (N, P)
    traced: int = 0

    @classmethod
    def of(cls, gbuffer: GBuffer, vpls: Vpls) -> Visibility:
        """An empty table for ``gbuffer``'s pixels and ``vpls`` (and every prefix of it)."""
        pairs = len(gbuffer.position) * len(vpls)
        if pairs > MAX_VISIBILITY_PAIRS:
            raise ValueError(
                f"{len(gbuffer.position)} pixels × {len(vpls)} VPLs is over "
                f"{MAX_VISIBILITY_PAIRS} pairs: fewer pixels or VPLs"
            )
        state = np.zeros((len(vpls), len(gbuffer.position)), np.int8)
        return cls(gbuffer.position.copy(), vpls.position.copy(), state)

    def check(self, gbuffer: GBuffer, vpls: Vpls) -> None:
        """Raise unless ``gbuffer`` is this table's and ``vpls`` its set or a prefix of it
        (the same points, exactly)."""
        if not np.array_equal(gbuffer.position, self.position):
            raise ValueError("the visibility table is of another G-buffer")
        n = len(vpls)
        if n > len(self.vpl_position) or not np.array_equal(vpls.position, self.vpl_position[:n]):
            raise ValueError("the VPLs are not the visibility table's set nor a prefix of it")

    def block(
        self,
        scene: VplScene,
        pixels: NDArray[np.int64],
        vpls: NDArray[np.int64],
        need: NDArray[np.bool_],
    ) -> NDArray[np.bool_]:
        """Whether each of ``pixels`` sees each VPL of ``vpls`` (the set's indices),
        ``(len(vpls), len(pixels))``, for the pairs ``need`` marks (False elsewhere): the
        kept answers, or shadow rays traced now and kept."""
        state = self.state[vpls][:, pixels]
        seen = (state == _SEEN) & need
        unknown = need & (state == _UNKNOWN)
        if unknown.any():
            slot, pixel = np.nonzero(unknown)
            row = pixels[pixel]
            rays = shadow_rays(scene, self.position[row], self.vpl_position[vpls[slot]])
            seen[slot, pixel] = rays
            self.state[vpls[slot], row] = np.where(rays, _SEEN, _BLOCKED)
            self.traced += len(rays)
        return seen
