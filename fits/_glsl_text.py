"""The pieces of generated GLSL that come from data: identifiers, literals, comments.

Nothing from a user's file or a dataset name reaches generated code unchecked:
identifiers are rebuilt from ``[a-z0-9_]`` only (no ``gl_`` prefix, no ``__``, which GLSL
reserves), comment text is reduced to printable ASCII with everything else spelled
``<U+XXXX>``, and numbers are printed so that they parse back to the exact float32.
"""

from __future__ import annotations

import re

import numpy as np

__all__ = ["comment", "glsl_float", "glsl_identifier", "glsl_int"]

#: Longest identifier stem taken from a name (GLSL allows 1024 characters; shorter reads).
MAX_IDENTIFIER = 40
_NOT_IDENTIFIER = re.compile(r"[^a-z0-9]+")
_GLSL_KEYWORDS = frozenset(
    """attribute const uniform varying buffer shared coherent volatile restrict readonly
    writeonly layout centroid flat smooth noperspective patch sample break continue do for
    while switch case default if else subroutine in out inout float double int void bool
    true false invariant precise discard return mat2 mat3 mat4 vec2 vec3 vec4 ivec2 ivec3
    ivec4 bvec2 bvec3 bvec4 uint uvec2 uvec3 uvec4 lowp mediump highp precision struct
    common partition active asm class union enum typedef template this resource goto
    inline noinline public static extern external interface long short half fixed
    unsigned superp input output filter sizeof cast namespace using""".split()
)


def glsl_identifier(name: str) -> str:
    """A GLSL identifier stem from ``name``: lower case, runs of anything outside
    ``[a-z0-9]`` become one ``_``; never empty, never a keyword, never ``gl_…``, never
    starting with a digit."""
    stem = _NOT_IDENTIFIER.sub("_", name.lower()).strip("_")[:MAX_IDENTIFIER].strip("_")
    if not stem or stem[0].isdigit() or stem.startswith("gl_") or stem in _GLSL_KEYWORDS:
        stem = f"m_{stem}".rstrip("_")
    return stem


def metal_identifier(key: str, dataset: str, is_default: bool) -> str:
    """The identifier of a metal in shader names: ``au`` for a registry default,
    ``au_johnson`` for another dataset, the file name for a user's file (``dataset ==
    "file"``): only ``[a-z0-9_]``."""
    if is_default or dataset == "file":
        return glsl_identifier(key)
    return glsl_identifier(f"{key}_{dataset}")


def comment(text: str) -> str:
    """``text`` safe inside a ``//`` comment: printable ASCII, one line, no backslash
    (a trailing one would continue the comment onto the next line)."""
    out = []
    for ch in text:
        if ch in "\r\n\t":
            out.append(" ")
        elif " " <= ch <= "~" and ch != "\\":
            out.append(ch)
        else:
            out.append(f"<U+{ord(ch):04X}>")
    return "".join(out)


def glsl_float(value: float) -> str:
    """The shortest decimal literal that parses back to ``float32(value)`` exactly."""
    single = np.float32(value)
    if not np.isfinite(single):
        raise ValueError(f"cannot write {value!r} as a GLSL float: not finite in float32")
    # Shortest digits that round-trip to this float32 (Dragon4 in unique mode; explicit,
    # so independent of numpy's print options, which other libraries change).
    magnitude = abs(float(single))
    if magnitude == 0 or 1e-4 <= magnitude < 1e8:
        text = np.format_float_positional(single, unique=True, trim="0")
    else:
        text = np.format_float_scientific(single, unique=True, trim="0", exp_digits=2)
    if not _parses_back(text, single):
        # Compilers may parse through double (strtod, then to float): nine significant
        # digits are far enough from any float32 midpoint to survive that double rounding.
        text = f"{float(single):.9g}"
    if not _parses_back(text, single) or not re.fullmatch(r"-?\d+(\.\d*)?(e[-+]?\d+)?", text):
        raise AssertionError(f"float32 literal {text!r} does not round-trip")  # pragma: no cover
    if "." not in text and "e" not in text:
        text += ".0"
    return text


def _parses_back(text: str, single: np.float32) -> bool:
    """Both ways a compiler may read a literal give ``single``: rounded straight to float32,
    and rounded to double first."""
    return bool(np.float32(text) == single and np.float32(float(text)) == single)


def glsl_int(value: int) -> str:
    """A GLSL int literal (32-bit signed range)."""
    number = int(value)
    if not -(2**31) < number < 2**31:
        raise ValueError(f"{value!r} does not fit a GLSL int")
    return str(number)
