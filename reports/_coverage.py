"""What the camera sees of each measured shape, checked before any effect measures.

A reflector, a receiver or a glass the camera sees at no pixel has nothing to measure;
the run refuses it (naming its table) before the Fresnel fits and every other effect's
work, not minutes into the run (issue 27: say what is wrong with an input before doing
any work). The camera's trace is :func:`geometry.traced_set`'s, memoised: the effects
read it back when they measure.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

import numpy as np

from shadefit import geometry

from ._schema import Node

__all__ = ["camera_image", "require_seen", "require_shapes_seen"]


class _Placed(Protocol):
    """A scene table that names one shape (a reflector, a receiver)."""

    @property
    def shape(self) -> str: ...

    @property
    def node(self) -> Node | None: ...


def camera_image(scene: geometry.SceneGeometry) -> geometry.Images:
    """The camera's traced view of the whole scene (memoised: the effects read it back)."""
    return geometry.traced_set(geometry.view_set(scene, scene.compile(), "camera"))[0]


def require_shapes_seen(scene: geometry.SceneGeometry, specs: Iterable[_Placed], what: str) -> None:
    """Refuse the first of ``specs`` (``what``: ``reflector``) whose shape is the first
    hit of no camera pixel."""
    ids = camera_image(scene).shape
    names = scene.compile().shape_names
    counts = np.bincount(ids[ids >= 0].reshape(-1), minlength=len(names))
    for spec in specs:
        require_seen(spec.node, f"{what} {spec.shape!r}", int(counts[names.index(spec.shape)]))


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
