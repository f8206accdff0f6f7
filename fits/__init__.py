"""Fitting cheap approximations to the exact references, the generic choice between
candidates, and emitting shaders (DESIGN.md, "I." and "Architecture", 4)."""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._accuracy import FitErrors as FitErrors
    from ._choice import Budget as Budget
    from ._choice import Candidate as Candidate
    from ._choice import Choice as Choice
    from ._choice import choose as choose
    from ._choice import pareto_front as pareto_front
    from ._cluster_emit import EmittedReceiver as EmittedReceiver
    from ._cluster_emit import clustering_part as clustering_part
    from ._emit import MODEL_TARGETS as MODEL_TARGETS
    from ._emit import FittedMetal as FittedMetal
    from ._emit import Provenance as Provenance
    from ._emit import constant_name as constant_name
    from ._emit import emit_glsl as emit_glsl
    from ._emit import emit_json as emit_json
    from ._emit import emit_materialx as emit_materialx
    from ._emit import fresnel_part as fresnel_part
    from ._emit import results as results
    from ._fitters import CLOSED_FORM as CLOSED_FORM
    from ._fitters import Fitted as Fitted
    from ._fitters import Fitter as Fitter
    from ._fresnel_fits import ALPHA_RANGE as ALPHA_RANGE
    from ._fresnel_fits import METHODS as METHODS
    from ._fresnel_fits import WEIGHTINGS as WEIGHTINGS
    from ._fresnel_fits import CorrectionFit as CorrectionFit
    from ._fresnel_fits import fit_correction as fit_correction
    from ._fresnel_fits import fit_corrections as fit_corrections
    from ._fresnel_fits import sample_cosines as sample_cosines
    from ._glsl_text import comment as comment
    from ._glsl_text import glsl_float as glsl_float
    from ._glsl_text import glsl_identifier as glsl_identifier
    from ._glsl_text import metal_identifier as metal_identifier
    from ._languages import LANGUAGES as LANGUAGES
    from ._languages import SHADER_TARGETS as SHADER_TARGETS
    from ._languages import Language as Language
    from ._languages import parse_target as parse_target
    from ._languages import target_language as target_language
    from ._model_fits import ModelFit as ModelFit
    from ._model_fits import fit_model as fit_model
    from ._model_fits import fit_models as fit_models
    from ._model_table import MODELS as MODELS
    from ._model_table import EmittedFresnel as EmittedFresnel
    from ._model_table import Model as Model
    from ._model_table import model as model
    from ._model_table import model_cost as model_cost
    from ._openpbr import OpenPbrMetal as OpenPbrMetal
    from ._openpbr import openpbr_metal as openpbr_metal
    from ._openpbr import openpbr_pair as openpbr_pair
    from ._openpbr import openpbr_reflectance as openpbr_reflectance
    from ._reflect_emit import EmittedReflector as EmittedReflector
    from ._reflect_emit import reflect_part as reflect_part
    from ._refract_emit import CHANNEL_PICKS as CHANNEL_PICKS
    from ._refract_emit import EmittedGlass as EmittedGlass
    from ._refract_emit import refract_part as refract_part
    from ._shader_file import GLSL_TARGETS as GLSL_TARGETS
    from ._shader_file import ShaderPart as ShaderPart
    from ._shader_file import assemble_glsl as assemble_glsl
    from ._shader_file import assemble_shader as assemble_shader
    from ._target_checks import CPU_TOLERANCE as CPU_TOLERANCE
    from ._target_checks import DEVICE_TOLERANCE as DEVICE_TOLERANCE
    from ._target_checks import TARGET_ANGLE as TARGET_ANGLE
    from ._target_checks import TARGET_SHARE as TARGET_SHARE
    from ._target_checks import TARGET_TOLERANCE as TARGET_TOLERANCE
    from ._target_checks import SampleCall as SampleCall
    from ._target_checks import TargetAgreement as TargetAgreement
    from ._target_checks import check_sample_function as check_sample_function
    from ._target_checks import check_targets as check_targets
    from ._target_checks import check_vpl_targets as check_vpl_targets
    from ._target_checks import checked as checked
    from ._target_checks import glsl_call as glsl_call
    from ._target_checks import sample_tolerance as sample_tolerance
    from ._targets import FIT_SAMPLES as FIT_SAMPLES
    from ._targets import TARGETS as TARGETS
    from ._targets import Target as Target
    from ._targets import evaluation_cosines as evaluation_cosines
    from ._targets import target as target
    from ._vpl_emit import EmittedVpl as EmittedVpl
    from ._vpl_emit import vpl_part as vpl_part

__getattr__, __dir__, __all__ = attach(__name__, __file__)
