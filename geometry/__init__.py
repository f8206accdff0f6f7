"""Geometry that theses II–IV share (DESIGN.md "Architecture", 2): exact ray–shape
intersections in JAX (float64 where the caller enables it, ``fresnel.float64``), the
closed forms their references use (solid angles, polygon irradiance), and Embree as a
second, independent ray engine. Below ``reflect``, ``clustering`` and ``vpl``.

This is the first part of the geometry issue: the scene schema and the GPU renders are
still to come.
"""

from ._embree import EmbreeHits as EmbreeHits
from ._embree import EmbreeTracer as EmbreeTracer
from ._irradiance import clip_polygon as clip_polygon
from ._irradiance import polygon_irradiance as polygon_irradiance
from ._rays import MISS as MISS
from ._rays import Hit as Hit
from ._rays import intersect_box as intersect_box
from ._rays import intersect_quad as intersect_quad
from ._rays import intersect_sphere as intersect_sphere
from ._rays import intersect_triangle as intersect_triangle
from ._solid_angle import quad_solid_angle as quad_solid_angle
from ._solid_angle import triangle_solid_angle as triangle_solid_angle
