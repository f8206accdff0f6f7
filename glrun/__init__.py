"""The leaf GL layer (DESIGN.md "Architecture", 1): everything that touches a GL driver
or the GLSL tool chain. Imports nothing of shadefit's physics.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._context import DEBIAN_GL_PACKAGES as DEBIAN_GL_PACKAGES
    from ._context import GLContext as GLContext
    from ._context import GLInfo as GLInfo
    from ._context import gl_context as gl_context
    from ._context import release_gl_context as release_gl_context
    from ._errors import GLUnavailableError as GLUnavailableError
    from ._errors import ShaderCompileError as ShaderCompileError
    from ._errors import ToolMissingError as ToolMissingError
    from ._glslang import STAGES as STAGES
    from ._glslang import validate_glsl as validate_glsl
    from ._library import LANGUAGE_FILES as LANGUAGE_FILES
    from ._library import glsl_library as glsl_library
    from ._library import merge_libraries as merge_libraries
    from ._library import shader_library as shader_library
    from ._raster import GBuffer as GBuffer
    from ._raster import RasterScene as RasterScene
    from ._raster import RasterView as RasterView
    from ._raster import render_gbuffers as render_gbuffers
    from ._render import render_fullscreen as render_fullscreen
    from ._samples import MAX_SAMPLES as MAX_SAMPLES
    from ._samples import render_sample_shader as render_sample_shader
    from ._samples import render_samples as render_samples
    from ._source import es_header as es_header
    from ._source import numbered as numbered
    from ._source import split_version as split_version
    from ._spirv import SpirvCost as SpirvCost
    from ._spirv import spirv_cost as spirv_cost
    from ._spirv import spirv_cost_hlsl as spirv_cost_hlsl
    from ._spirv import spirv_cost_samples as spirv_cost_samples
    from ._targets import LANGUAGES as LANGUAGES
    from ._targets import TARGET_TOOLS as TARGET_TOOLS
    from ._targets import run_samples as run_samples
    from ._targets import target_runner as target_runner
    from ._targets import target_tools as target_tools
    from ._targets import wgsl_runner as wgsl_runner
    from ._transform import SilentFailureError as SilentFailureError
    from ._transform import Timing as Timing
    from ._transform import evaluate as evaluate
    from ._transform import time_evaluation as time_evaluation
    from ._webgpu import WebGPUAdapter as WebGPUAdapter
    from ._webgpu import webgpu_adapter as webgpu_adapter

__getattr__, __dir__, __all__ = attach(__name__, __file__)
