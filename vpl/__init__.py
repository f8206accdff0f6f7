"""Thesis IV (DESIGN.md "IV."): virtual point lights with contribution-driven
visibility. Light paths from the scene's lights leave VPLs (:func:`shoot`); the GPU
computes every VPL's unoccluded contribution to every pixel of the camera's G-buffer
and marks the pairs above τ of the pixel's total; the CPU traces Embree shadow rays for
the marked pairs only, in parallel with the GPU's next batch (:func:`render`); a run's
candidates of one VPL set share that work (:func:`sweep`, reading full visibility's
shadow rays from a :class:`Visibility`). The references: full visibility
(:func:`full_visibility`), a path tracer (:func:`path_traced`) and the furnace's closed
forms. Above ``geometry`` and ``glrun``.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._furnace import furnace_camera as furnace_camera
    from ._furnace import furnace_clamp_factor as furnace_clamp_factor
    from ._furnace import furnace_radiance as furnace_radiance
    from ._furnace import furnace_scene as furnace_scene
    from ._gather import COINCIDENT as COINCIDENT
    from ._gather import MAX_PIXELS as MAX_PIXELS
    from ._gather import GBuffer as GBuffer
    from ._gather import camera_gbuffer as camera_gbuffer
    from ._gather import pair_contributions as pair_contributions
    from ._gather import unoccluded as unoccluded
    from ._glsl import glsl_source as glsl_source
    from ._glsl import shader_source as shader_source
    from ._gpu import BATCH as BATCH
    from ._gpu import LIBRARY as LIBRARY
    from ._gpu import GpuFunctions as GpuFunctions
    from ._gpu import total_pass as total_pass
    from ._gpu import vpl_texture as vpl_texture
    from ._paths import MAX_DEPTH as MAX_DEPTH
    from ._paths import MAX_PATHS as MAX_PATHS
    from ._paths import MAX_VPLS as MAX_VPLS
    from ._paths import Vpls as Vpls
    from ._paths import shoot as shoot
    from ._reference import MAX_SAMPLES as MAX_SAMPLES
    from ._reference import Reference as Reference
    from ._reference import path_traced as path_traced
    from ._render import MODES as MODES
    from ._render import Settings as Settings
    from ._render import VplImage as VplImage
    from ._render import full_visibility as full_visibility
    from ._render import nonzero_pairs as nonzero_pairs
    from ._render import render as render
    from ._scene import SPHERE_SEGMENTS as SPHERE_SEGMENTS
    from ._scene import Emitters as Emitters
    from ._scene import VplScene as VplScene
    from ._sweep import Sweep as Sweep
    from ._sweep import sweep as sweep
    from ._visibility import MAX_VISIBILITY_PAIRS as MAX_VISIBILITY_PAIRS
    from ._visibility import Visibility as Visibility
    from ._visibility import shadow_rays as shadow_rays

__getattr__, __dir__, __all__ = attach(__name__, __file__)
