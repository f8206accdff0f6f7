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
#: Samples over cos θ ∈ [0, 1] a fit sees by default, and the most a user may ask for
#: (a fit holds a few dense arrays of this length per candidate).
FIT_SAMPLES = 512
MAX_FIT_SAMPLES = 1 << 16
#: Points of each evaluation grid on which every reported error is measured (one
#: uniform in θ, one uniform in cos θ).
EVALUATION_SAMPLES = 2049
