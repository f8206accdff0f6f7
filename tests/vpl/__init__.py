"""Tests of thesis IV (``vpl``): the shipped Cornell box, small, shared by the tests."""

from __future__ import annotations

from functools import cache

from shadefit import vpl
from shadefit.reports._geometry_scene import read_geometry
from shadefit.reports._schema import read_toml

#: The Cornell box's G-buffer size in the tests.
SIZE = (32, 32)


@cache
def cornell() -> tuple[vpl.VplScene, vpl.GBuffer]:
    """The shipped Cornell box and its camera's G-buffer at :data:`SIZE`."""
    geometry = read_geometry(read_toml(None, "cornell.toml"), ())
    assert geometry is not None and geometry.camera is not None
    scene = vpl.VplScene.from_compiled(geometry.compile(), geometry.lights)
    return scene, vpl.camera_gbuffer(scene, geometry.camera, SIZE)
