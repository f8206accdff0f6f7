"""What the camera sees of each measured shape, checked before any effect measures.

A reflector, a receiver or a glass the camera sees at no pixel has nothing to measure;
the run refuses it (naming its table) before the Fresnel fits and every other effect's
work, not minutes into the run (issue 27: say what is wrong with an input before doing
any work). The camera's trace is :func:`geometry.traced_set`'s, memoised: the effects
read it back when they measure.
"""

from __future__ import annotations

import numpy as np

from shadefit import geometry

from ._schema import Node

__all__ = ["camera_pixels", "require_seen"]


def camera_pixels(scene: geometry.SceneGeometry) -> dict[str, int]:
    """The camera pixels whose first hit is each shape (the room's faces included), by
    the shape's name."""
    compiled = scene.compile()
    ids = geometry.traced_set(geometry.view_set(scene, compiled, "camera"))[0].shape
    counts = np.bincount(ids[ids >= 0].reshape(-1), minlength=len(compiled.shape_names))
    return {name: int(counts[i]) for i, name in enumerate(compiled.shape_names)}


def require_seen(node: Node | None, what: str, count: int, remedy: str = "the shape") -> None:
    """Refuse ``what`` (``reflector 'ball'``) where the camera sees it at ``count`` = 0
    pixels, with the file and line of ``node`` (its scene table)."""
    if count > 0:
        return
    message = (
        f"{what} covers no pixel of the camera: it has nothing to measure (move the camera "
        f"or {remedy})"
    )
    raise node.error(message) if node is not None else ValueError(message)
