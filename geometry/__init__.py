"""Geometry that theses II–IV share (DESIGN.md "Architecture", 2): scenes whose radiance
is known in closed form everywhere (:class:`SceneGeometry`), the exact float64 JAX ray
tracer (:func:`trace`, :func:`occluded`), Embree as a second, independent ray engine
(:class:`EmbreeTracer`), the closed forms the references use (solid angles, polygon
irradiance), the camera and cube-map views, and the same views rasterised on the GPU
(:func:`gpu_images`, through ``glrun``) beside their traced references
(:func:`traced_images`, :func:`compare_images`). Below ``reflect``, ``clustering`` and
``vpl``; above ``glrun``.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._compare import DISTANCE_TOLERANCE as DISTANCE_TOLERANCE
    from ._compare import EDGE_LIMIT as EDGE_LIMIT
    from ._compare import MISMATCH_LIMIT as MISMATCH_LIMIT
    from ._compare import NORMAL_TOLERANCE as NORMAL_TOLERANCE
    from ._compare import RADIANCE_TOLERANCE as RADIANCE_TOLERANCE
    from ._compare import Comparison as Comparison
    from ._compare import compare_images as compare_images
    from ._compare import corner_hits as corner_hits
    from ._compare import pattern_pieces as pattern_pieces
    from ._compare import summarise as summarise
    from ._embree import EmbreeHits as EmbreeHits
    from ._embree import EmbreeTracer as EmbreeTracer
    from ._glass import GlassBox as GlassBox
    from ._glass import GlassSphere as GlassSphere
    from ._glass import glass_centre as glass_centre
    from ._irradiance import clip_polygon as clip_polygon
    from ._irradiance import polygon_irradiance as polygon_irradiance
    from ._mesh import MAX_MESH_TRIANGLES as MAX_MESH_TRIANGLES
    from ._mesh import MeshError as MeshError
    from ._mesh import load_mesh as load_mesh
    from ._patterns import RADIANCE_GLSL as RADIANCE_GLSL
    from ._patterns import pattern_radiance as pattern_radiance
    from ._rays import MISS as MISS
    from ._rays import Hit as Hit
    from ._rays import intersect_box as intersect_box
    from ._rays import intersect_quad as intersect_quad
    from ._rays import intersect_sphere as intersect_sphere
    from ._rays import intersect_triangle as intersect_triangle
    from ._refraction import GlassPath as GlassPath
    from ._refraction import glass_hit as glass_hit
    from ._refraction import refract as refract
    from ._refraction import trace_glass as trace_glass
    from ._render import Images as Images
    from ._render import ViewSet as ViewSet
    from ._render import gpu_images as gpu_images
    from ._render import gpu_set as gpu_set
    from ._render import scene_views as scene_views
    from ._render import traced_images as traced_images
    from ._render import traced_set as traced_set
    from ._render import view_set as view_set
    from ._scene import ROOM_FACES as ROOM_FACES
    from ._scene import Camera as Camera
    from ._scene import CompiledScene as CompiledScene
    from ._scene import Light as Light
    from ._scene import Pattern as Pattern
    from ._scene import ReferencePoint as ReferencePoint
    from ._scene import SceneGeometry as SceneGeometry
    from ._scene import Shape as Shape
    from ._scene import Surface as Surface
    from ._scene import Transform as Transform
    from ._scene import shape_bounds as shape_bounds
    from ._scene import shape_contains as shape_contains
    from ._solid_angle import quad_solid_angle as quad_solid_angle
    from ._solid_angle import triangle_solid_angle as triangle_solid_angle
    from ._tracer import SceneArrays as SceneArrays
    from ._tracer import SceneHit as SceneHit
    from ._tracer import occluded as occluded
    from ._tracer import scene_arrays as scene_arrays
    from ._tracer import trace as trace
    from ._tracer import trace_each as trace_each
    from ._tracer import trace_rays as trace_rays
    from ._views import CUBE_FACE_BASIS as CUBE_FACE_BASIS
    from ._views import CUBE_FACES as CUBE_FACES
    from ._views import View as View
    from ._views import camera_view as camera_view
    from ._views import cube_directions as cube_directions
    from ._views import cube_views as cube_views
    from ._views import view_rays as view_rays

__getattr__, __dir__, __all__ = attach(__name__, __file__)
