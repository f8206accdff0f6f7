"""Fitting cheap approximations to the exact references (DESIGN.md, "I." and "fits")."""

from ._accuracy import FitErrors as FitErrors
from ._emit import GLSL_TARGETS as GLSL_TARGETS
from ._emit import FittedMetal as FittedMetal
from ._emit import Provenance as Provenance
from ._emit import emit_glsl as emit_glsl
from ._emit import emit_json as emit_json
from ._emit import emit_materialx as emit_materialx
from ._emit import results as results
from ._fresnel_fits import ALPHA_RANGE as ALPHA_RANGE
from ._fresnel_fits import METHODS as METHODS
from ._fresnel_fits import WEIGHTINGS as WEIGHTINGS
from ._fresnel_fits import CorrectionFit as CorrectionFit
from ._fresnel_fits import fit_correction as fit_correction
from ._fresnel_fits import fit_corrections as fit_corrections
from ._fresnel_fits import sample_cosines as sample_cosines
from ._model_fits import CLOSED_FORM as CLOSED_FORM
from ._model_fits import ModelFit as ModelFit
from ._model_fits import fit_model as fit_model
from ._model_fits import fit_models as fit_models
from ._targets import FIT_SAMPLES as FIT_SAMPLES
from ._targets import TARGETS as TARGETS
from ._targets import Target as Target
from ._targets import target as target
