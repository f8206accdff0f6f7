"""Running a function of one float, written in HLSL, Metal or WGSL, over sample inputs,
to check it against its GLSL twin by numbers:

- HLSL: glslang's HLSL front end (``glslangValidator -D``) to SPIR-V, spirv-cross back to
  GLSL 330, run on the GL device;
- WGSL: parsed and validated by naga, translated by naga to GLSL 330, run on the GL
  device;
- Metal: no Metal compiler runs on Linux. Metal is C++14-based, so the source is
  compiled as C++17 by g++ against ``glrun/msl/metal_stdlib`` (a CPU stand-in for the
  part of the Metal library the shaders call, float32 throughout, floating constants
  single precision) and run on the CPU;
- GLSL: run on the GL device as it is.

Each evaluates ``call`` (an expression of the float ``c``, giving three floats) at
``c = i / (count − 1)``, ``i = 0 … count − 1``: the same float32 inputs for every
language (the GPU derives ``i`` from ``gl_FragCoord.x``).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ._errors import ShaderCompileError, ToolMissingError
from ._render import render_fullscreen
from ._source import split_version

__all__ = ["LANGUAGES", "MAX_COUNT", "TARGET_TOOLS", "run_function", "target_tools"]

#: Shading languages a function can be run in.
LANGUAGES = ("glsl", "hlsl", "msl", "wgsl")
#: The tools each language needs: (command, Debian package or where it comes from).
TARGET_TOOLS = {
    "glsl": (),
    "hlsl": (("glslangValidator", "glslang-tools"), ("spirv-cross", "spirv-cross")),
    "msl": (("g++", "g++"),),
    "wgsl": (("naga", "naga-cli, from crates.io: cargo install naga-cli"),),
}
#: Samples at most in one run (one row of a float target).
MAX_COUNT = 8192
TOOL_TIMEOUT_S = 120


def target_tools(language: str) -> list[str]:
    """The paths of ``language``'s tools; :class:`ToolMissingError` names a missing one
    and its package."""
    paths = []
    for command, package in TARGET_TOOLS[language]:
        path = shutil.which(command)
        if path is None:
            raise ToolMissingError(f"{command} not found (install {package})")
        paths.append(path)
    return paths


def _run(command: list[str], what: str, source: str) -> str:
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=TOOL_TIMEOUT_S, check=False
        )
    except subprocess.TimeoutExpired:
        raise ShaderCompileError(
            f"{what}: timed out after {TOOL_TIMEOUT_S} s", "", source
        ) from None
    if done.returncode != 0:
        log = f"{done.stdout}{done.stderr}"
        raise ShaderCompileError(f"{what} failed:\n{log}", log, source)
    return done.stdout


def _glsl_main(library: str, call: str, count: int) -> str:
    _, body = split_version(library)
    return (
        "#version 330 core\n"
        f"{body}\n"
        "out vec4 sf_out;\n"
        "void main() {\n"
        f"    float c = float(int(gl_FragCoord.x)) / float({count - 1});\n"
        f"    sf_out = vec4({call}, 1.0);\n"
        "}\n"
    )


def _hlsl_main(library: str, call: str, count: int) -> str:
    return (
        f"{library}\n"
        "float4 main(float4 sf_position : SV_Position) : SV_Target {\n"
        f"    float c = float(int(sf_position.x)) / float({count - 1});\n"
        f"    return float4({call}, 1.0);\n"
        "}\n"
    )


def _wgsl_main(library: str, call: str, count: int) -> str:
    return (
        f"{library}\n"
        "@fragment\n"
        "fn main(@builtin(position) sf_position: vec4<f32>) -> @location(0) vec4<f32> {\n"
        f"    let c = f32(i32(sf_position.x)) / f32({count - 1});\n"
        f"    return vec4<f32>({call}, 1.0);\n"
        "}\n"
    )


def _msl_main(library: str, call: str, count: int) -> str:
    return (
        "#define constant const\n"  # Metal's address space of a global constant
        f"{library}\n"
        "#include <cstdio>\n"
        "int main() {\n"
        f"    for (int i = 0; i < {count}; ++i) {{\n"
        f"        float c = float(i) / float({count - 1});\n"
        f"        float3 v = {call};\n"
        '        std::printf("%.9g %.9g %.9g\\n", v.x, v.y, v.z);\n'
        "    }\n"
        "}\n"
    )


def _on_gpu(fragment: str, count: int, name: str) -> NDArray[np.float32]:
    image = render_fullscreen(fragment, (count, 1), name=name)
    return image[0, :, :3].copy()


def run_function(
    language: str, library: str, call: str, count: int = 1025, *, name: str = "target"
) -> NDArray[np.float32]:
    """``call`` after the source ``library`` (in ``language``) at ``count`` inputs
    ``c = i / (count − 1)``: ``(count, 3)`` float32."""
    if language not in LANGUAGES:
        raise ValueError(f"language is one of {', '.join(LANGUAGES)}; got {language!r}")
    if not 2 <= count <= MAX_COUNT:
        raise ValueError(f"2 to {MAX_COUNT} samples; got {count}")
    tools = target_tools(language)
    if language == "glsl":
        return _on_gpu(_glsl_main(library, call, count), count, name)
    with tempfile.TemporaryDirectory(prefix="shadefit-target-") as folder:
        root = Path(folder)
        if language == "hlsl":
            source = _hlsl_main(library, call, count)
            (root / "f.hlsl").write_text(source, encoding="utf-8")
            validator, cross = tools
            _run(
                [
                    validator,
                    "-D",
                    "-V",
                    "-S",
                    "frag",
                    "-e",
                    "main",
                    str(root / "f.hlsl"),
                    "-o",
                    str(root / "f.spv"),
                ],
                f"{name}: glslangValidator -D (HLSL)",
                source,
            )
            glsl = _run(
                [cross, "--version", "330", str(root / "f.spv")], f"{name}: spirv-cross", source
            )
            return _on_gpu(glsl, count, f"{name}_hlsl")
        if language == "wgsl":
            source = _wgsl_main(library, call, count)
            (root / "f.wgsl").write_text(source, encoding="utf-8")
            (naga,) = tools
            _run(
                [
                    naga,
                    str(root / "f.wgsl"),
                    str(root / "f.frag"),
                    "--profile",
                    "core330",
                    "--entry-point",
                    "main",
                ],
                f"{name}: naga (WGSL)",
                source,
            )
            glsl = (root / "f.frag").read_text(encoding="utf-8")
            return _on_gpu(glsl, count, f"{name}_wgsl")
        source = _msl_main(library, call, count)
        (root / "f.cpp").write_text(source, encoding="utf-8")
        (compiler,) = tools
        shim = resources.files(__package__).joinpath("msl")
        _run(
            [
                compiler,
                "-std=c++17",
                "-O1",
                "-ffp-contract=off",
                "-fsingle-precision-constant",
                "-fno-fast-math",
                "-Wall",
                "-Werror",
                "-Wno-unused-function",
                "-I",
                str(shim),
                str(root / "f.cpp"),
                "-o",
                str(root / "f"),
            ],
            f"{name}: g++ (Metal as C++)",
            source,
        )
        out = _run([str(root / "f")], f"{name}: the compiled Metal", source)
        values = np.array([line.split() for line in out.splitlines()], np.float32)
        if values.shape != (count, 3):
            raise ShaderCompileError(
                f"{name}: the compiled Metal wrote {values.shape} values", out, source
            )
        return values
