"""Fresnel reflectance of metals: exact spectral references and their RGB projection.

Thesis result I (DESIGN.md, "I. Fresnel for metals"). Conventions: docs/conventions.md.
"""

from ._atomic import write_atomically as write_atomically
from ._colorimetry import COLOUR_SPACES as COLOUR_SPACES
from ._colorimetry import ColourSettings as ColourSettings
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
from ._errors import DataError as DataError
from ._errors import RangeError as RangeError
from ._errors import UnknownNameError as UnknownNameError
from ._model_table import MODELS as MODELS
from ._model_table import Model as Model
from ._model_table import StaticCost as StaticCost
from ._model_table import glsl_source as glsl_source
from ._model_table import model as model
from ._optical_constants import DispersionFormula as DispersionFormula
from ._optical_constants import OpticalConstants as OpticalConstants
from ._optical_constants import SampledConstants as SampledConstants
from ._optical_constants import Tabulated as Tabulated
from ._optical_constants import WavelengthGrid as WavelengthGrid
from ._precision import float64 as float64
from ._refractiveindex_formulas import evaluate_formula as evaluate_formula
from ._registry import Metal as Metal
from ._registry import RegistryEntry as RegistryEntry
from ._registry import load_material as load_material
from ._registry import load_metal as load_metal
from ._registry import metal_datasets as metal_datasets
from ._registry import registry as registry
from ._spectral import THREE_WAVELENGTHS_NM as THREE_WAVELENGTHS_NM
from ._spectral import rgb_reflectance as rgb_reflectance
from ._spectral import spectral_reflectance as spectral_reflectance
from ._spectral import three_wavelength_constants as three_wavelength_constants
from ._spectral import three_wavelength_reflectance as three_wavelength_reflectance
from ._user_files import load_optical_constants as load_optical_constants
from ._user_files import parse_csv as parse_csv
from ._user_files import parse_refractiveindex_yaml as parse_refractiveindex_yaml
