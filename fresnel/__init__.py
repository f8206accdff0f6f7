"""Fresnel reflectance of metals: exact spectral references and their RGB projection.

Thesis result I (DESIGN.md, "I. Fresnel for metals"). Conventions: docs/conventions.md.
"""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._atomic import write_atomically as write_atomically
    from ._colorimetry import COLOUR_SPACES as COLOUR_SPACES
    from ._colorimetry import OBSERVERS as OBSERVERS
    from ._colorimetry import ColourSettings as ColourSettings
    from ._colorimetry import channel_wavelengths as channel_wavelengths
    from ._colorimetry import delta_e_2000 as delta_e_2000
    from ._colorimetry import delta_e_2000_lab as delta_e_2000_lab
    from ._colorimetry import out_of_gamut as out_of_gamut
    from ._colorimetry import rgb_to_display as rgb_to_display
    from ._colorimetry import rgb_to_lab as rgb_to_lab
    from ._colorimetry import rgb_weights as rgb_weights
    from ._colorimetry import spectrum_to_rgb as spectrum_to_rgb
    from ._conductor import conductor_reflectance as conductor_reflectance
    from ._conductor import conductor_reflectance_sp as conductor_reflectance_sp
    from ._conductor import dielectric_reflectance as dielectric_reflectance
    from ._conductor import normal_incidence_reflectance as normal_incidence_reflectance
    from ._dielectric import DielectricFresnel as DielectricFresnel
    from ._dielectric import brewster_cosine as brewster_cosine
    from ._dielectric import critical_cosine as critical_cosine
    from ._dielectric import dielectric_fresnel as dielectric_fresnel
    from ._dielectric import refraction_cosine as refraction_cosine
    from ._errors import DataError as DataError
    from ._errors import RangeError as RangeError
    from ._errors import UnknownNameError as UnknownNameError
    from ._errors import UserError as UserError
    from ._errors import close_matches as close_matches
    from ._errors import unknown_name as unknown_name
    from ._glasses import FRAUNHOFER_NM as FRAUNHOFER_NM
    from ._glasses import Glass as Glass
    from ._glasses import GlassEntry as GlassEntry
    from ._glasses import abbe_number as abbe_number
    from ._glasses import glass_label as glass_label
    from ._glasses import glass_material as glass_material
    from ._glasses import glass_registry as glass_registry
    from ._glasses import load_glass as load_glass
    from ._glsl import glsl_source as glsl_source
    from ._glsl import shader_source as shader_source
    from ._models import F82_COS as F82_COS
    from ._models import GULBRANDSEN_R_MAX as GULBRANDSEN_R_MAX
    from ._models import LAZANYI_INT_MAX_ALPHA as LAZANYI_INT_MAX_ALPHA
    from ._models import exact_rgb as exact_rgb
    from ._models import f82 as f82
    from ._models import f82_a as f82_a
    from ._models import f82_a_from_tint as f82_a_from_tint
    from ._models import f82_tint as f82_tint
    from ._models import gulbrandsen as gulbrandsen
    from ._models import gulbrandsen_from_nk as gulbrandsen_from_nk
    from ._models import gulbrandsen_to_nk as gulbrandsen_to_nk
    from ._models import lazanyi as lazanyi
    from ._models import lazanyi_int as lazanyi_int
    from ._models import schlick as schlick
    from ._models import whole_power as whole_power
    from ._optical_constants import DispersionFormula as DispersionFormula
    from ._optical_constants import OpticalConstants as OpticalConstants
    from ._optical_constants import SampledConstants as SampledConstants
    from ._optical_constants import Tabulated as Tabulated
    from ._optical_constants import WavelengthGrid as WavelengthGrid
    from ._precision import enable_compilation_cache as enable_compilation_cache
    from ._precision import float64 as float64
    from ._refractiveindex_formulas import evaluate_formula as evaluate_formula
    from ._registry import USER_FILE as USER_FILE
    from ._registry import Metal as Metal
    from ._registry import RegistryEntry as RegistryEntry
    from ._registry import load_material as load_material
    from ._registry import load_metal as load_metal
    from ._registry import metal_datasets as metal_datasets
    from ._registry import metal_label as metal_label
    from ._registry import registry as registry
    from ._spectral import THREE_WAVELENGTHS_NM as THREE_WAVELENGTHS_NM
    from ._spectral import rgb_reflectance as rgb_reflectance
    from ._spectral import spectral_reflectance as spectral_reflectance
    from ._spectral import three_wavelength_constants as three_wavelength_constants
    from ._spectral import three_wavelength_reflectance as three_wavelength_reflectance
    from ._user_files import load_optical_constants as load_optical_constants
    from ._user_files import parse_csv as parse_csv
    from ._user_files import parse_refractiveindex_yaml as parse_refractiveindex_yaml

__getattr__, __dir__, __all__ = attach(__name__, __file__)
