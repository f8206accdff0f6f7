"""Image files of rendered views: OpenEXR (float32, through the ``OpenEXR`` package) for
the numbers, PNG for the eye (clipped to [0, 1] and sRGB-encoded; a heat map for
differences), and the display layout of a cube map (a horizontal cross).

Images arrive as GL reads them (row 0 at the bottom) and are flipped once, here.
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "cube_cross",
    "exr_bytes",
    "heat_png",
    "panels_png",
    "radiance_png",
    "side_by_side",
]

#: The colour of pixels left out of a comparison.
_EDGE_BLUE = (40, 60, 160)
#: Where each cube face goes in the display cross (row, column), faces in GL order.
_CROSS = {0: (1, 2), 1: (1, 0), 2: (0, 1), 3: (2, 1), 4: (1, 1), 5: (1, 3)}


def cube_cross(faces: NDArray[np.float64], fill: float = 0.0) -> NDArray[np.float64]:
    """Six faces ``(6, n, n, ...)`` as a 3×4 cross, in display order (row 0 at the top):
    +Y above, −X +Z +X −Z across, −Y below. A face's texel row 0 (t = 0) is its top row
    (the OpenGL specification's cube-map layout), so the cross is continuous at every
    shared edge; the result is flipped to GL's bottom-up rows like every other image."""
    n = faces.shape[1]
    out = np.full((3 * n, 4 * n, *faces.shape[3:]), fill, dtype=np.float64)
    for face, (row, col) in _CROSS.items():
        out[row * n : (row + 1) * n, col * n : (col + 1) * n] = faces[face]
    return out[::-1]


def _encode_srgb(linear: NDArray[np.float64]) -> NDArray[np.uint8]:
    x = np.clip(np.nan_to_num(linear, nan=0.0, posinf=1.0), 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(srgb * 255).astype(np.uint8)


def _png(rgb: NDArray[np.uint8]) -> bytes:
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    info.add_text("Software", "shadefit")
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb[::-1])).save(buffer, format="PNG", pnginfo=info)
    return buffer.getvalue()


def radiance_png(radiance: NDArray[np.float64], exposure: float = 1.0) -> bytes:
    """Linear RGB ``(h, w, 3)`` (row 0 at the bottom) as an 8-bit sRGB PNG."""
    return _png(_encode_srgb(radiance * exposure))


def _heat(
    values: NDArray[np.float64], limit: float, mask: NDArray[np.bool_] | None = None
) -> NDArray[np.uint8]:
    """Black (0) through red and yellow to white (``limit`` and above); pixels of
    ``mask`` (edges, not compared) in blue."""
    x = np.clip(np.nan_to_num(values / limit, nan=1.0, posinf=1.0), 0.0, 1.0)
    rgb = np.stack([np.clip(3 * x, 0, 1), np.clip(3 * x - 1, 0, 1), np.clip(3 * x - 2, 0, 1)], -1)
    heat = np.round(rgb * 255).astype(np.uint8)
    if mask is not None:
        heat[mask] = _EDGE_BLUE
    return heat


def heat_png(
    values: NDArray[np.float64], limit: float, mask: NDArray[np.bool_] | None = None
) -> bytes:
    """Non-negative values ``(h, w)`` as a heat map saturating at ``limit``; pixels of
    ``mask`` (edges, not compared) in blue."""
    return _png(_heat(values, limit, mask))


def side_by_side(panels: Sequence[NDArray[np.uint8]], gap: int = 4) -> NDArray[np.uint8]:
    """Images ``(h, w, 3)`` of one height in a row, with a white gap."""
    height = panels[0].shape[0]
    parts: list[NDArray[np.uint8]] = []
    for panel in panels:
        if parts:
            parts.append(np.full((height, gap, 3), 255, np.uint8))
        parts.append(panel)
    return np.concatenate(parts, axis=1)


def comparison_png(
    traced: NDArray[np.float64],
    gpu: NDArray[np.float64],
    difference: NDArray[np.float64],
    limit: float,
    mask: NDArray[np.bool_],
) -> bytes:
    """Traced, GPU and their difference (heat map to ``limit``, edges blue) in a row."""
    heat = _heat(difference, limit, mask)
    return _png(side_by_side([_encode_srgb(traced), _encode_srgb(gpu), heat]))


def crop_box(mask: NDArray[np.bool_], margin: int = 6) -> tuple[slice, slice]:
    """The rows and columns around the True pixels of ``mask`` (non-empty), ``margin``
    more on each side where the image has them."""
    rows, cols = np.nonzero(mask)
    return (
        slice(max(rows.min() - margin, 0), rows.max() + margin + 1),
        slice(max(cols.min() - margin, 0), cols.max() + margin + 1),
    )


def panels_png(
    radiance: Sequence[NDArray[np.float64]], difference: NDArray[np.float64], limit: float
) -> bytes:
    """Radiance images ``(h, w, 3)`` and a heat map of ``difference`` (to ``limit``) in a
    row."""
    heat = _heat(difference, limit)
    return _png(side_by_side([*(_encode_srgb(r) for r in radiance), heat]))


def pixels_png(
    image: NDArray[np.float64],
    pixel: NDArray[np.int64],
    colours: Sequence[NDArray[np.float64]],
    error: NDArray[np.float64],
    limit: float,
) -> bytes:
    """Each of ``colours`` (``(N, 3)``: the values of the camera pixels ``pixel``, flat
    indices) drawn over ``image`` (``(h, w, 3)``) and cropped around those pixels, then
    ``error`` (``(N,)``) there as a heat map to ``limit``, in a row (:func:`panels_png`)."""
    mask = np.zeros(image.shape[:2], bool)
    mask.reshape(-1)[pixel] = True
    rows, cols = crop_box(mask)
    pictures = []
    for colour in colours:
        picture = image.reshape(-1, 3).copy()
        picture[pixel] = colour
        pictures.append(picture.reshape(image.shape)[rows, cols])
    heat = np.zeros(mask.size)
    heat[pixel] = error
    return panels_png(pictures, heat.reshape(mask.shape)[rows, cols], limit)


def exr_bytes(channels: Mapping[str, NDArray[Any]], comments: Mapping[str, str]) -> bytes:
    """An OpenEXR file (ZIP-compressed, float32, or uint32 for integer arrays) of the
    named channels ``(h, w)`` (row 0 at the bottom, written top-down)."""
    import OpenEXR

    data = {}
    for name, array in channels.items():
        a = np.asarray(array)[::-1]
        data[name] = np.ascontiguousarray(
            a.astype(np.uint32) if np.issubdtype(a.dtype, np.integer) else a.astype(np.float32)
        )
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, **comments}
    handle, path = tempfile.mkstemp(suffix=".exr")
    os.close(handle)
    try:
        with OpenEXR.File(header, data) as image:
            image.write(path)
        with open(path, "rb") as file:
            return file.read()
    finally:
        os.unlink(path)
