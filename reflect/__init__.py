"""Thesis II: ideal reflections from a distance-storing localized cube map (DESIGN.md
"II."), and refraction through glass by the same search (issue 29: :mod:`._refract`).
The lookups (classical, box proxy, fixed-point, secant, robust) in JAX (:func:`lookup`)
and GLSL (``reflect/glsl``), the environments they read (:class:`CubeMap`,
:class:`ExactEnvironment`), and their errors against the exact ray trace
(:mod:`reflect._errors`). Above ``geometry``; below ``fits`` and ``reports``.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._environment import CubeMap as CubeMap
    from ._environment import Environment as Environment
    from ._environment import ExactEnvironment as ExactEnvironment
    from ._environment import PaddedCube as PaddedCube
    from ._environment import bucket as bucket
    from ._environment import cube_map as cube_map
    from ._environment import fetch as fetch
    from ._environment import padded as padded
    from ._errors import FALLBACK_NAMES as FALLBACK_NAMES
    from ._errors import HIDDEN_TOLERANCE as HIDDEN_TOLERANCE
    from ._errors import RAY_OFFSET as RAY_OFFSET
    from ._errors import Found as Found
    from ._errors import MetricSet as MetricSet
    from ._errors import Samples as Samples
    from ._errors import angles as angles
    from ._errors import angles_between as angles_between
    from ._errors import camera_samples as camera_samples
    from ._errors import evaluate as evaluate
    from ._errors import measure as measure
    from ._errors import metrics as metrics
    from ._errors import read as read
    from ._errors import reference as reference
    from ._errors import sphere_samples as sphere_samples
    from ._glsl import glsl_source as glsl_source
    from ._glsl import method_call as method_call
    from ._glsl import method_function as method_function
    from ._glsl import shader_source as shader_source
    from ._gpu import run_reflection as run_reflection
    from ._knobs import BUDGET_METRICS as BUDGET_METRICS
    from ._knobs import KNOB_GRAMMAR as KNOB_GRAMMAR
    from ._knobs import METHODS as METHODS
    from ._knobs import REFRACT_GRAMMAR as REFRACT_GRAMMAR
    from ._knobs import Method as Method
    from ._knobs import RefractMethod as RefractMethod
    from ._knobs import fetches as fetches
    from ._methods import FALLBACKS as FALLBACKS
    from ._methods import Lookup as Lookup
    from ._methods import box_exit as box_exit
    from ._methods import lookup as lookup
    from ._refract import INSIDE_OFFSET as INSIDE_OFFSET
    from ._refract import MAX_SEGMENTS as MAX_SEGMENTS
    from ._refract import REFRACT_CODES as REFRACT_CODES
    from ._refract import RefractLookup as RefractLookup
    from ._refract import channel_reflectance as channel_reflectance
    from ._refract import glass_map as glass_map
    from ._refract import refract_lookup as refract_lookup
    from ._refract import schlick_dielectric as schlick_dielectric
    from ._refract_errors import REFERENCE_INTERNAL as REFERENCE_INTERNAL
    from ._refract_errors import GlassReference as GlassReference
    from ._refract_errors import GlassSamples as GlassSamples
    from ._refract_errors import RefractMeasurement as RefractMeasurement
    from ._refract_errors import RefractMetrics as RefractMetrics
    from ._refract_errors import glass_reference as glass_reference
    from ._refract_errors import glass_samples as glass_samples
    from ._refract_errors import refract_measure as refract_measure

__getattr__, __dir__, __all__ = attach(__name__, __file__)
