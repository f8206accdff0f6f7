"""The names and counts that scene files, budget files and the command line share, each
defined once (and importable without JAX, so that ``shadefit --help`` stays fast).

The first entry of each tuple is the default.
"""

from __future__ import annotations

__all__ = [
    "COLOUR_SPACE_NAMES",
    "DEFAULT_ILLUMINANT",
    "EVALUATION_SAMPLES",
    "FIT_METHODS",
    "FIT_SAMPLES",
    "GLSL_VERSIONS",
    "ILLUMINANT_NAMES",
    "MAX_FIT_SAMPLES",
    "MODEL_NAMES",
    "OBSERVER_NAMES",
    "OUT_OF_GAMUT_POLICIES",
    "SHADER_TARGETS",
    "WEIGHTINGS",
]

#: How the cheap models are fitted (DESIGN.md "I."): least squares, the thesis' boundary
#: conditions, or the largest absolute error.
FIT_METHODS = ("lsq", "boundary", "minimax")
#: The Fresnel models, in fits.MODELS order (the command line's help names them without
#: importing JAX; a test holds the two equal).
MODEL_NAMES = ("schlick", "f82", "lazanyi_int", "lazanyi", "exact_rgb", "gulbrandsen")
#: Sample weightings over the angle of incidence: uniform in cos θ, uniform in θ,
#: cosine-weighted hemisphere.
WEIGHTINGS = ("cos", "angle", "hemisphere")
#: GLSL targets: OpenGL 3.3 core, OpenGL ES 3.0 (WebGL 2), OpenGL 4.5 core.
GLSL_VERSIONS = ("330", "300es", "450")
#: Shader targets (fits.SHADER_TARGETS; a test holds them equal).
SHADER_TARGETS = ("glsl330", "glsl300es", "glsl450", "hlsl", "msl", "wgsl")
#: Linear RGB working spaces.
COLOUR_SPACE_NAMES = ("srgb", "acescg", "display-p3")
#: Colour-matching functions.
OBSERVER_NAMES = ("cie1931-2", "cie1964-10", "cie2015-2", "cie2015-10")
#: What an OpenPBR export does with a colour outside [0, 1]: clip each channel, or divide
#: F0 and F82 by the largest F0 channel (keeping the hue) and clip what is left.
OUT_OF_GAMUT_POLICIES = ("clip", "normalise")
DEFAULT_ILLUMINANT = "D65"
#: The illuminants colour-science tabulates (``colour.SDS_ILLUMINANTS``, 0.4.7; a test
#: holds the two equal), so that a scene's illuminant is checked without importing it.
ILLUMINANT_NAMES = (
    "A",
    "B",
    "C",
    "D50",
    "D55",
    "D60",
    "D65",
    "D75",
    "E",
    "FL1",
    "FL2",
    "FL3",
    "FL4",
    "FL5",
    "FL6",
    "FL7",
    "FL8",
    "FL9",
    "FL10",
    "FL11",
    "FL12",
    "FL3.1",
    "FL3.2",
    "FL3.3",
    "FL3.4",
    "FL3.5",
    "FL3.6",
    "FL3.7",
    "FL3.8",
    "FL3.9",
    "FL3.10",
    "FL3.11",
    "FL3.12",
    "FL3.13",
    "FL3.14",
    "FL3.15",
    "HP1",
    "HP2",
    "HP3",
    "HP4",
    "HP5",
    "LED-B1",
    "LED-B2",
    "LED-B3",
    "LED-B4",
    "LED-B5",
    "LED-BH1",
    "LED-RGB1",
    "LED-V1",
    "LED-V2",
    "ID65",
    "ID50",
    "ISO 7589 Photographic Daylight",
    "ISO 7589 Sensitometric Daylight",
    "ISO 7589 Studio Tungsten",
    "ISO 7589 Sensitometric Studio Tungsten",
    "ISO 7589 Photoflood",
    "ISO 7589 Sensitometric Photoflood",
    "ISO 7589 Sensitometric Printer",
)
#: Samples over cos θ ∈ [0, 1] a fit sees by default, and the most a user may ask for
#: (a fit holds a few dense arrays of this length per candidate).
FIT_SAMPLES = 512
MAX_FIT_SAMPLES = 1 << 16
#: Points of each evaluation grid on which every reported error is measured (one
#: uniform in θ, one uniform in cos θ).
EVALUATION_SAMPLES = 2049
