"""Bad geometry in a scene file: each problem named with the file, the line and the
field, before any work; meshes read from OBJ and PLY through trimesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shadefit import geometry
from shadefit.fresnel import DataError
from shadefit.reports import load_scene

HEADER = """name = "t"
[materials.gold]
metal = "Au"
[fresnel]
budget = { max_abs = 0.1, delta_e = 5.0 }
[room]
min = [-2.0, 0.0, -2.0]
max = [2.0, 3.0, 2.0]
surface = "wall"
[surfaces.wall]
kind = "emitter"
radiance = { pattern = "constant", colour = [1.0, 1.0, 1.0] }
[surfaces.gold]
kind = "metal"
material = "gold"
"""

OBJ = """# a tetrahedron
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vt 0 0
vt 1 0
vt 0 1
vt 1 1
f 1/1 3/3 2/2
f 1/1 2/2 4/4
f 1/1 4/4 3/3
f 2/2 3/3 4/4
"""

PLY = """ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
3 0 1 2
3 0 2 3
"""


def _scene(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(HEADER + extra, encoding="utf-8")
    return path


def _error(tmp_path: Path, extra: str) -> str:
    with pytest.raises(DataError) as caught:
        load_scene(_scene(tmp_path, extra))
    return str(caught.value)


@pytest.mark.parametrize(
    ("extra", "line", "field", "message"),
    [
        (
            '[[shapes]]\nkind = "box"\nsize = [1.0, 0.0, 1.0]\nsurface = "wall"\n',
            18,
            "shapes.0.size",
            "degenerate",
        ),
        (
            '[[shapes]]\nkind = "sphere"\nradius = nan\nsurface = "wall"\n',
            18,
            "shapes.0.radius",
            "finite",
        ),
        (
            "[[shapes]]\n"
            'kind = "quad"\n'
            "size = [1.0, 1.0]\n"
            'surface = "wall"\n'
            "transform = { translate = [0.0, inf, 0.0] }\n",
            20,
            "shapes.0.transform.translate.1",
            "finite",
        ),
        (
            '[[shapes]]\nkind = "cone"\nsurface = "wall"\n',
            17,
            "shapes.0.kind",
            "box, sphere, quad, mesh",
        ),
        (
            '[[shapes]]\nkind = "box"\nsize = [1.0, 1.0, 1.0]\nsurface = "paint"\n',
            19,
            "shapes.0.surface",
            "unknown surface 'paint'",
        ),
        ('[surfaces.glow]\nkind = "neon"\n', 17, "surfaces.glow.kind", "emitter, diffuse, metal"),
        (
            '[surfaces.tin]\nkind = "metal"\nmaterial = "tin"\n',
            18,
            "surfaces.tin.material",
            "unknown material 'tin'",
        ),
        (
            "[points.out]\nposition = [0.0, 5.0, 0.0]\n",
            17,
            "points.out.position",
            "not inside the room",
        ),
        (
            "[[shapes]]\n"
            'kind = "box"\n'
            "size = [1.0, 1.0, 1.0]\n"
            'surface = "wall"\n'
            "transform = { translate = [0.0, 1.0, 0.0] }\n"
            "[points.inside]\n"
            "position = [0.1, 1.1, 0.0]\n",
            22,
            "points.inside.position",
            "inside the solid shape 'box_0'",
        ),
        (
            '[[shapes]]\nkind = "sphere"\nradius = 3.0\nsurface = "wall"\n',
            16,
            "shapes.0",
            "reaches outside the room",
        ),
        (
            "[camera]\nposition = [0.0, 1.0, 0.0]\nlook_at = [0.0, 1.0, 0.0]\n",
            18,
            "camera.look_at",
            "its own position",
        ),
        (
            "[camera]\n"
            "position = [0.0, 1.0, 0.0]\n"
            "look_at = [0.0, 1.0, -1.0]\n"
            "resolution = [100000, 10]\n",
            19,
            "camera.resolution.0",
            "[1, 8192]",
        ),
        (
            "[[shapes]]\n"
            'kind = "box"\n'
            "size = [1.0, 1.0, 1.0]\n"
            'surface = "wall"\n'
            "transform = { scale = [1.0, -1.0, 1.0] }\n",
            20,
            "shapes.0.transform.scale",
            "positive",
        ),
        (
            '[[lights]]\nkind = "point"\nposition = [0.0, 1.0, 0.0]\npower = [0.0, 0.0, 0.0]\n',
            19,
            "lights.0.power",
            "some power",
        ),
    ],
)
def test_bad_geometry_names_file_line_and_field(
    tmp_path: Path, extra: str, line: int, field: str, message: str
) -> None:
    text = _error(tmp_path, extra)
    assert f"scene.toml, line {line}: `{field}`:" in text, text
    assert message in text, text


def test_geometry_needs_a_room(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(
        "[materials.gold]\n"
        'metal = "Au"\n'
        "[fresnel]\n"
        "budget = { max_abs = 0.1, delta_e = 5.0 }\n"
        "[camera]\n"
        "position = [0.0, 1.0, 0.0]\n",
        encoding="utf-8",
    )
    with pytest.raises(DataError, match="needs a `\\[room\\]`"):
        load_scene(path)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such file"),
        ("", "the file is empty"),
        ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "degenerate"),
        ("this is not a mesh\n\x00\x01", "no triangles"),
    ],
)
def test_bad_mesh_files(tmp_path: Path, content: str | None, message: str) -> None:
    if content is not None:
        (tmp_path / "part.obj").write_text(content, encoding="utf-8")
    text = _error(tmp_path, '[[shapes]]\nkind = "mesh"\nfile = "part.obj"\nsurface = "wall"\n')
    assert "line 18: `shapes.0.file`:" in text and "part.obj" in text and message in text, text


def test_obj_and_ply_meshes_are_read_placed_and_traced(tmp_path: Path) -> None:
    (tmp_path / "tetra.obj").write_text(OBJ, encoding="utf-8")
    (tmp_path / "square.ply").write_text(PLY, encoding="utf-8")
    # The point inside the closed tetrahedron is refused; outside it is accepted.
    text = _error(
        tmp_path,
        '[[shapes]]\nname = "tetra"\nkind = "mesh"\nfile = "tetra.obj"\nsurface = "wall"\n'
        "transform = { translate = [0.0, 1.0, 0.0], scale = 0.5 }\n"
        "[points.inside]\nposition = [0.05, 1.05, 0.05]\n",
    )
    assert "inside the solid shape 'tetra'" in text
    scene = load_scene(
        _scene(
            tmp_path,
            '[[shapes]]\nname = "tetra"\nkind = "mesh"\nfile = "tetra.obj"\nsurface = "wall"\n'
            "transform = { translate = [0.0, 1.0, 0.0], scale = 0.5 }\n"
            '[[shapes]]\nname = "square"\nkind = "mesh"\nfile = "square.ply"\nsurface = "gold"\n'
            "transform = { translate = [1.0, 2.0, 1.0], rotate = [90.0, 0.0, 0.0] }\n",
        )
    )
    assert scene.geometry is not None
    compiled = scene.geometry.compile()
    tetra = compiled.shape_names.index("tetra")
    assert np.sum(compiled.triangle_shape == tetra) == 4
    # The OBJ's texture coordinates reach the triangles.
    assert np.any(compiled.triangle_uvs[compiled.triangle_shape == tetra] == 1.0)
    # A ray straight down onto the tetrahedron's base corner region meets its top face.
    hit = geometry.trace(compiled, np.array([0.05, 2.5, 0.05]), np.array([0.0, -1.0, 0.0]))
    assert hit.shape[0] == tetra
    np.testing.assert_allclose(hit.point[0, 1], 1.0 + 0.5 * (1 - 0.1 / 0.5 * 1.0), rtol=1e-12)
    # The PLY square rotated 90° about x lies in the plane y = 2 (a metal, out of cube maps).
    square = compiled.shape_names.index("square")
    corners = compiled.triangles[compiled.triangle_shape == square].reshape(-1, 3)
    np.testing.assert_allclose(corners[:, 1], 2.0, atol=1e-12)
    assert not np.any(compiled.without_reflectors().triangle_shape == square)


def test_a_room_face_cannot_be_a_metal(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(HEADER.replace('surface = "wall"\n', 'surface = "wall"\nfloor = "gold"\n', 1))
    with pytest.raises(
        DataError, match=r"line 10: `room.floor`: the room's floor cannot be a metal"
    ):
        load_scene(path)
