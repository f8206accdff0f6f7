"""Triangle meshes from OBJ and PLY files, read by ``trimesh`` (not a parser of our own),
checked before they reach a tracer: a bounded file size and triangle count, finite
coordinates, no degenerate (zero-area or collinear) triangles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_MESH_BYTES", "MAX_MESH_TRIANGLES", "MeshError", "load_mesh"]

#: A mesh file is read only up to this size.
MAX_MESH_BYTES = 64 * 1024 * 1024
#: Triangles at most in one mesh (the float64 tracer takes a mesh through Embree's BVH:
#: its rays/s hardly change from 10^2 to 10^6 triangles, benchmarks/bench_geometry.py).
MAX_MESH_TRIANGLES = 200_000
#: A triangle whose area is below this fraction of its longest edge squared is
#: degenerate (its normal is noise).
DEGENERATE_AREA = 1e-12
FORMATS = (".obj", ".ply")


class MeshError(ValueError):
    """A mesh file that cannot be used; the message says why (without the file name,
    which the caller adds with the scene file's line)."""


def load_mesh(path: Path) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Triangles ``(M, 3, 3)`` and, when the file has texture coordinates, their
    per-corner ``(M, 3, 2)``."""
    if path.suffix.lower() not in FORMATS:
        raise MeshError(f"expected an OBJ or PLY file ({', '.join(FORMATS)}), got {path.suffix!r}")
    if not path.is_file():
        raise MeshError("no such file")
    size = path.stat().st_size
    if size == 0:
        raise MeshError("the file is empty")
    if size > MAX_MESH_BYTES:
        raise MeshError(f"{size} bytes; at most {MAX_MESH_BYTES}")
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh", process=False, skip_materials=True)
    except Exception as error:  # trimesh raises many kinds for malformed files
        raise MeshError(f"not a readable {path.suffix[1:].upper()} mesh ({error})") from None
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64)
    if len(faces) == 0 or len(vertices) == 0:
        raise MeshError("the file holds no triangles")
    if len(faces) > MAX_MESH_TRIANGLES:
        raise MeshError(f"{len(faces)} triangles; at most {MAX_MESH_TRIANGLES}")
    if not np.all(np.isfinite(vertices)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(vertices), axis=1))[0])
        raise MeshError(f"vertex {bad} is not finite: {vertices[bad].tolist()}")
    triangles = vertices[faces]
    edges = triangles[:, [1, 2, 0]] - triangles
    longest = np.max(np.sum(edges * edges, axis=-1), axis=-1)
    area2 = np.linalg.norm(np.cross(edges[:, 0], -edges[:, 2]), axis=-1)
    degenerate = ~(area2 > DEGENERATE_AREA * longest)
    if np.any(degenerate):
        bad = int(np.flatnonzero(degenerate)[0])
        raise MeshError(
            f"triangle {bad} (of {len(faces)}) is degenerate: zero area or collinear corners "
            f"{triangles[bad].tolist()}"
        )
    uv = getattr(getattr(mesh, "visual", None), "uv", None)
    uvs = None
    if uv is not None and len(uv) == len(vertices):
        uvs = np.asarray(uv, dtype=np.float64)[faces]
        if not np.all(np.isfinite(uvs)):
            uvs = None
    return triangles, uvs
