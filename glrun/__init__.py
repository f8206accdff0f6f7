"""The leaf GL layer (DESIGN.md "Architecture", 1): everything that touches a GL driver
or the GLSL tool chain. Imports nothing of shadefit's physics.
"""

from ._errors import GLUnavailableError as GLUnavailableError
from ._errors import ShaderCompileError as ShaderCompileError
from ._errors import ToolMissingError as ToolMissingError
from ._glslang import STAGES as STAGES
from ._glslang import validate_glsl as validate_glsl
from ._source import numbered as numbered
