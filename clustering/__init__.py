"""Thesis III: glossy and diffuse reflections from a clustered localized cube map
(DESIGN.md "III."). The cube map's texels (:class:`CubeTexels`), their reduction into
M × M clusters a face (:func:`reduce`, in JAX; its GLSL twin in ``clustering/glsl``),
the four solid-angle variants and three lobes that shade from them (:func:`shade`), and
the references they are measured against (:mod:`clustering._reference`). Above
``geometry``; below ``fits`` and ``reports``.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._clusters import COS_FLOOR as COS_FLOOR
    from ._clusters import Clusters as Clusters
    from ._clusters import clusters_from_texture as clusters_from_texture
    from ._clusters import clusters_texture as clusters_texture
    from ._clusters import reduce as reduce
    from ._cube import CubeTexels as CubeTexels
    from ._cube import box_texels as box_texels
    from ._cube import cube_texels as cube_texels
    from ._cube import texel_solid_angles as texel_solid_angles
    from ._estimates import FresnelTable as FresnelTable
    from ._estimates import shade as shade
    from ._estimates import solid_angles as solid_angles
    from ._glsl import glsl_source as glsl_source
    from ._glsl import lobe_function as lobe_function
    from ._glsl import shader_source as shader_source
    from ._glsl import variant_function as variant_function
    from ._gpu import reduction_textures as reduction_textures
    from ._gpu import run_reduction as run_reduction
    from ._gpu import run_shading as run_shading
    from ._knobs import KNOB_GRAMMAR as KNOB_GRAMMAR
    from ._knobs import LOBE_GRAMMAR as LOBE_GRAMMAR
    from ._knobs import LOBES as LOBES
    from ._knobs import MAX_EXPONENT as MAX_EXPONENT
    from ._knobs import MAX_REFERENCE_SIZE as MAX_REFERENCE_SIZE
    from ._knobs import MAX_SIDE as MAX_SIDE
    from ._knobs import VARIANTS as VARIANTS
    from ._knobs import Lobe as Lobe
    from ._knobs import check_side as check_side
    from ._knobs import cluster_count as cluster_count
    from ._knobs import knob as knob
    from ._knobs import parse_knob as parse_knob
    from ._lobes import lobe_weights as lobe_weights
    from ._lobes import spread as spread
    from ._reference import box_irradiance as box_irradiance
    from ._reference import sh_irradiance as sh_irradiance
    from ._reference import texel_quads as texel_quads
    from ._reference import texel_reference as texel_reference
    from ._reference import traced_irradiance as traced_irradiance
    from ._refined import FRAME_DIFFUSE_REFINEMENT as FRAME_DIFFUSE_REFINEMENT
    from ._refined import FRAME_DIFFUSE_SIZE as FRAME_DIFFUSE_SIZE
    from ._refined import REFINEMENTS as REFINEMENTS
    from ._refined import ConvergedReference as ConvergedReference
    from ._refined import FrameReference as FrameReference
    from ._refined import converged_reference as converged_reference
    from ._refined import edge_texels as edge_texels
    from ._refined import frame_reference as frame_reference
    from ._refined import refined_reference as refined_reference
    from ._refined import refinement_cells as refinement_cells

__getattr__, __dir__, __all__ = attach(__name__, __file__)
