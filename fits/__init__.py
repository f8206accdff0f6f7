"""Fitting cheap approximations to the exact references (DESIGN.md, "I." and "fits")."""

from ._fresnel_fits import ALPHA_RANGE as ALPHA_RANGE
from ._fresnel_fits import METHODS as METHODS
from ._fresnel_fits import WEIGHTINGS as WEIGHTINGS
from ._fresnel_fits import CorrectionFit as CorrectionFit
from ._fresnel_fits import fit_correction as fit_correction
from ._fresnel_fits import sample_cosines as sample_cosines
