"""Running a call written in HLSL, Metal or WGSL over sample inputs, to check it against
its GLSL twin by numbers: up to four three-vectors a sample, with 2-D textures and cube
maps bound (:func:`run_samples`, the twin of :func:`glrun.render_samples`):

- HLSL: glslang's HLSL front end (``glslangValidator -D``) to SPIR-V, spirv-cross back to
  GLSL 330, run on the GL device;
- WGSL: run as a compute shader by wgpu-native, a WebGPU implementation (through
  wgpu-py; :mod:`._webgpu`: on Mesa's lavapipe where there is no GPU); where wgpu finds
  no adapter, parsed and validated by naga, translated by naga to GLSL 330 and run on
  the GL device (:func:`wgsl_runner` says which ran);
- Metal: no Metal compiler runs on Linux. Metal is C++14-based, so the source is
  compiled as C++17 by g++ against ``glrun/msl/metal_stdlib`` (a CPU stand-in for the
  part of the Metal library the shaders call, float32 throughout, floating constants
  single precision) and run on the CPU, the library in an unnamed namespace (internal
  linkage: g++ compiles only the functions the call reaches, 0.9 → 0.4 s a build of the
  default scene's file);
- GLSL: run on the GL device as it is.

The same float32 inputs reach every language: sample ``i``'s from float textures at pixel
``(i mod 256, i div 256)`` on the GPU, from binary files on the CPU.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shadefit.data.cache import cache_directory
from shadefit.data.memo import memoised

from ._context import gl_context
from ._errors import ShaderCompileError, ToolMissingError
from ._memo import code_text, on_device, with_tools, with_tools_key
from ._samples import INPUTS, render_sample_shader, render_samples, sample_count
from ._webgpu import WebGPUAdapter, rgba, run_wgsl_compute, webgpu_adapter

__all__ = [
    "LANGUAGES",
    "TARGET_TOOLS",
    "run_samples",
    "target_runner",
    "target_tools",
    "wgsl_runner",
]

#: Shading languages a function can be run in.
LANGUAGES = ("glsl", "hlsl", "msl", "wgsl")
#: The tools each language needs: (command, Debian package or where it comes from).
TARGET_TOOLS = {
    "glsl": (),
    "hlsl": (("glslangValidator", "glslang-tools"), ("spirv-cross", "spirv-cross")),
    "msl": (("g++", "g++"),),
    "wgsl": (("naga", "naga-cli, from crates.io: cargo install naga-cli"),),
}
TOOL_TIMEOUT_S = 120


def target_tools(language: str) -> list[str]:
    """The paths of ``language``'s tools; :class:`ToolMissingError` names a missing one
    and its package. WGSL needs none where wgpu has an adapter (:func:`wgsl_runner`)."""
    if language == "wgsl" and isinstance(webgpu_adapter(), WebGPUAdapter):
        return []
    paths = []
    for command, package in TARGET_TOOLS[language]:
        path = shutil.which(command)
        if path is None:
            also = (
                f"; and no WebGPU adapter runs WGSL: {webgpu_adapter()}"
                if language == "wgsl"
                else ""
            )
            raise ToolMissingError(f"{command} not found (install {package}){also}")
        paths.append(path)
    return paths


def wgsl_runner() -> str:
    """Which implementation runs WGSL here, in the words of the report and the gate rows:
    the WebGPU adapter (``wgpu 0.32.0 (wgpu-native), llvmpipe (...), Vulkan``), or the
    naga fallback and why wgpu is not used."""
    adapter = webgpu_adapter()
    if isinstance(adapter, WebGPUAdapter):
        return adapter.describe()
    return f"naga to GLSL 330 on the GL device (no WebGPU adapter: {adapter})"


def target_runner(language: str) -> str:
    """What runs ``language``'s functions here (a row's ``ran_on``): the GL device for
    GLSL and cross-compiled HLSL, the WebGPU adapter (or naga's fallback) for WGSL, the
    CPU for Metal."""
    if language == "wgsl":
        return wgsl_runner()
    if language == "msl":
        return "g++ (Metal as C++17) on the CPU"
    device = gl_context().info.describe()
    if language == "hlsl":
        return f"glslangValidator -D and spirv-cross to GLSL 330 on {device}"
    return device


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


#: Before the Metal as C++: the C++ headers the wrapper uses, then Metal's address spaces
#: (a global ``constant``, a ``thread`` reference) as plain C++.
_MSL_PRELUDE = (
    "#include <cstdio>\n"
    "#include <cstdlib>\n"
    "#include <string>\n"
    "#include <vector>\n"
    "#define constant const\n"
    "#define thread\n"
    "#include <metal_stdlib>\n"
    "using namespace metal;\n"
)


def _hlsl_to_glsl(source: str, root: Path, tools: list[str], name: str) -> str:
    """HLSL (entry ``main``, a fragment shader) → SPIR-V (glslang's HLSL front end) →
    GLSL 330 (spirv-cross)."""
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
    return _run([cross, "--version", "330", str(root / "f.spv")], f"{name}: spirv-cross", source)


def _wgsl_to_glsl(source: str, root: Path, tools: list[str], name: str) -> str:
    """WGSL (entry ``main``, a fragment shader) → validated by naga → GLSL 330 (naga)."""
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
    return (root / "f.frag").read_text(encoding="utf-8")


#: g++'s flags for the Metal as C++ (and for its precompiled prelude, which must match).
_MSL_FLAGS = (
    "-std=c++17",
    "-O1",
    "-ffp-contract=off",
    "-fsingle-precision-constant",
    "-fno-fast-math",
    "-Wall",
    "-Werror",
    "-Wno-unused-function",
)
#: The prelude's header, which the generated sources include first (so that g++ can use
#: its precompiled form: the C++ headers were most of each build's second).
PRELUDE_HEADER = "shadefit_msl_prelude.h"


def _msl_shim() -> Path:
    return Path(str(resources.files(__package__).joinpath("msl")))


_PRELUDES: dict[str, Path] = {}  # compiler → its prelude folder, in this process


def _msl_prelude(compiler: str) -> Path:
    """:func:`_build_prelude`'s folder for ``compiler``, once a process (again when its
    header was removed meanwhile, e.g. by ``shadefit cache --clear``)."""
    known = _PRELUDES.get(compiler)
    if known is None or not (known / PRELUDE_HEADER).is_file():
        known = _PRELUDES[compiler] = _build_prelude(compiler)
    return known


def _build_prelude(compiler: str) -> Path:
    """A folder holding :data:`PRELUDE_HEADER` and, where it could be built, its
    precompiled form (``.gch``), in the cache folder (``msl-pch``) under a key of the
    compiler build, the flags, the prelude and the stand-in library: built once, then
    every Metal build reads it. Where the cache folder cannot hold it, a folder of the
    header alone (g++ then reads the headers as before); g++ ignores a precompiled header
    that does not match, so a stale one costs time, never a result."""
    shim = _msl_shim()
    digest = hashlib.sha256()
    for part in (*with_tools_key([compiler]), *_MSL_FLAGS, _MSL_PRELUDE):
        digest.update(repr(part).encode())
    for header in sorted(shim.rglob("*")):
        if header.is_file():
            digest.update(header.name.encode() + header.read_bytes())
    folder = cache_directory("msl-pch") / digest.hexdigest()[:20]
    if (folder / f"{PRELUDE_HEADER}.gch").is_file():
        return folder
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        building = Path(tempfile.mkdtemp(prefix=".building-", dir=folder.parent))
        (building / PRELUDE_HEADER).write_text(_MSL_PRELUDE, encoding="utf-8")
        _run(
            [
                compiler,
                *_MSL_FLAGS,
                "-I",
                str(shim),
                "-x",
                "c++-header",
                str(building / PRELUDE_HEADER),
                "-o",
                str(building / f"{PRELUDE_HEADER}.gch"),
            ],
            "g++ (the Metal prelude, precompiled)",
            _MSL_PRELUDE,
        )
        try:
            os.replace(building, folder)  # whole, or not at all
        except OSError:  # another process put it there first
            shutil.rmtree(building, ignore_errors=True)
        if (folder / f"{PRELUDE_HEADER}.gch").is_file():
            return folder
    except (OSError, ShaderCompileError):
        pass
    plain = Path(tempfile.mkdtemp(prefix="shadefit-msl-"))
    atexit.register(shutil.rmtree, plain, True)
    (plain / PRELUDE_HEADER).write_text(_MSL_PRELUDE, encoding="utf-8")
    return plain


def _run_msl(source: str, root: Path, tools: list[str], name: str) -> str:
    """Metal as C++17 against the CPU stand-in library, compiled and run in ``root``."""
    (root / "f.cpp").write_text(source, encoding="utf-8")
    (compiler,) = tools
    _run(
        [
            compiler,
            *_MSL_FLAGS,
            "-I",
            str(_msl_prelude(compiler)),
            "-I",
            str(_msl_shim()),
            str(root / "f.cpp"),
            "-o",
            str(root / "f"),
        ],
        f"{name}: g++ (Metal as C++)",
        source,
    )
    return _run([str(root / "f"), str(root)], f"{name}: the compiled Metal", source)


# -- sample points with textures ---------------------------------------------------------
_INPUT_NAMES = tuple(letter for _, letter in INPUTS)  # the GLSL runner's, a … d
#: Names the wrappers declare beside the inputs and the textures.
_WRAPPER_NAMES = ("sf_coord", "sf_out", "sf_folder", "sf_read")


def _check_resources(
    textures: Mapping[str, NDArray[np.float32]], cubes: Mapping[str, NDArray[np.float32]]
) -> None:
    for key in (*textures, *cubes):
        if (
            not key.isidentifier()
            or not key.startswith("sf_")
            or key.startswith("sf_in_")
            or key in _WRAPPER_NAMES
        ):
            raise ValueError(
                f"a texture's name is sf_<name> (not sf_in_..., {', '.join(_WRAPPER_NAMES)}); "
                f"got {key!r}"
            )
    for key, faces in cubes.items():
        if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2]:
            raise ValueError(f"{key}: a cube map is (6, n, n, c); got {faces.shape}")
    for key, image in textures.items():
        if image.ndim not in (2, 3):
            raise ValueError(f"{key}: a texture is (h, w) or (h, w, c); got {image.shape}")


def _hlsl_samples(
    library: str, call: str, inputs: int, textures: Sequence[str], cubes: Sequence[str]
) -> str:
    lines = [library, ""]
    lines += [f"Texture2D<float4> sf_in_{a};" for a in _INPUT_NAMES[:inputs]]
    lines += [f"Texture2D<float4> {key};" for key in textures]
    for key in cubes:
        lines += [f"TextureCube<float4> {key};", f"SamplerState {key}_sampler;"]
    lines += [
        "float4 main(float4 sf_coord : SV_Position) : SV_Target {",
        "    int3 p = int3(int2(sf_coord.xy), 0);",
        *(f"    float3 {a} = sf_in_{a}.Load(p).xyz;" for a in _INPUT_NAMES[:inputs]),
        f"    return {call};",
        "}",
    ]
    return "\n".join(lines) + "\n"


def _wgsl_samples(
    library: str, call: str, inputs: int, textures: Sequence[str], cubes: Sequence[str]
) -> tuple[str, dict[str, str]]:
    """The WGSL wrapper, and naga's GLSL name of each texture (by its binding)."""
    lines = [library, ""]
    names: dict[str, str] = {}
    binding = 0
    for key, kind in [
        *((f"sf_in_{a}", "texture_2d<f32>") for a in _INPUT_NAMES[:inputs]),
        *((key, "texture_2d<f32>") for key in textures),
        *((key, "texture_cube<f32>") for key in cubes),
    ]:
        lines.append(f"@group(0) @binding({binding}) var {key}: {kind};")
        names[f"_group_0_binding_{binding}_fs"] = key
        binding += 1
        if kind == "texture_cube<f32>":
            lines.append(f"@group(0) @binding({binding}) var {key}_sampler: sampler;")
            binding += 1
    lines += [
        "@fragment",
        "fn main(@builtin(position) sf_coord: vec4<f32>) -> @location(0) vec4<f32> {",
        "    let p = vec2<i32>(sf_coord.xy);",
        *(f"    let {a} = textureLoad(sf_in_{a}, p, 0).xyz;" for a in _INPUT_NAMES[:inputs]),
        f"    return {call};",
        "}",
    ]
    return "\n".join(lines) + "\n", names


def _msl_samples(
    library: str,
    call: str,
    n: int,
    inputs: int,
    textures: Mapping[str, tuple[int, int]],
    cubes: Mapping[str, int],
) -> str:
    lines = [
        f'#include "{PRELUDE_HEADER}"',
        "namespace {  // the library's functions unused by the call are not compiled",
        library,
        "}  // namespace",
        "static std::vector<float> sf_read(const std::string& path, size_t count) {",
        "    std::vector<float> v(count);",
        '    FILE* f = std::fopen(path.c_str(), "rb");',
        "    if (!f || std::fread(v.data(), sizeof(float), count, f) != count) {",
        '        std::fprintf(stderr, "cannot read %s\\n", path.c_str());',
        "        std::exit(2);",
        "    }",
        "    std::fclose(f);",
        "    return v;",
        "}",
        "int main(int, char** argv) {",
        "    const std::string sf_folder = argv[1];",
        *(
            f'    std::vector<float> sf_in_{a} = sf_read(sf_folder + "/in_{a}.bin", {3 * n});'
            for a in _INPUT_NAMES[:inputs]
        ),
    ]
    for key, (height, width) in textures.items():
        lines += [
            f'    std::vector<float> {key}_data = sf_read(sf_folder + "/{key}.bin", '
            f"{height * width * 4});",
            f"    texture2d<float> {key};",
            f"    {key}.width = {width};",
            f"    {key}.height = {height};",
            f"    {key}.data = {key}_data.data();",
        ]
    for key, size in cubes.items():
        lines += [
            f'    std::vector<float> {key}_data = sf_read(sf_folder + "/{key}.bin", '
            f"{6 * size * size * 4});",
            f"    texturecube<float> {key};",
            f"    {key}.size = {size};",
            f"    {key}.data = {key}_data.data();",
            f"    sampler {key}_sampler;",
        ]
    lines += [
        f"    std::vector<float> sf_out({4 * n});",
        f"    for (size_t i = 0; i < {n}; ++i) {{",
        *(
            f"        float3 {a}(sf_in_{a}[3 * i], sf_in_{a}[3 * i + 1], sf_in_{a}[3 * i + 2]);"
            for a in _INPUT_NAMES[:inputs]
        ),
        f"        float4 v = {call};",
        "        sf_out[4 * i] = v.x;",
        "        sf_out[4 * i + 1] = v.y;",
        "        sf_out[4 * i + 2] = v.z;",
        "        sf_out[4 * i + 3] = v.w;",
        "    }",
        '    FILE* f = std::fopen((sf_folder + "/out.bin").c_str(), "wb");',
        f"    if (!f || std::fwrite(sf_out.data(), sizeof(float), {4 * n}, f) != {4 * n}) {{",
        "        return 3;",
        "    }",
        "    return std::fclose(f) == 0 ? 0 : 3;",
        "}",
    ]
    return "\n".join(lines) + "\n"


def _renamed(glsl: str, names: Mapping[str, str], name: str) -> str:
    """The cross-compiled GLSL with its sampler uniforms renamed to the textures'."""
    for generated, key in names.items():
        glsl = re.sub(rf"\b{re.escape(generated)}\b", key, glsl)
    for declared in re.findall(r"uniform\s+sampler\w+\s+(\w+)\s*;", glsl):
        if declared not in names.values():
            raise ShaderCompileError(
                f"{name}: the cross-compiled GLSL declares a sampler {declared!r} the runner "
                f"does not know",
                "",
                glsl,
            )
    return glsl


def run_samples(
    language: str,
    library: str,
    call: str,
    inputs: Sequence[NDArray[np.floating]],
    *,
    textures: Mapping[str, NDArray[np.float32]] | None = None,
    cubes: Mapping[str, NDArray[np.float32]] | None = None,
    name: str = "samples",
) -> NDArray[np.float32]:
    """:func:`render_samples` in ``language``: ``call`` (a four-vector expression in that
    language of the three-vector inputs ``a`` … ``d``, of the 2-D ``textures`` and of
    the ``cubes``, with ``<cube>_sampler`` beside each cube outside GLSL) for every
    sample of ``inputs`` (``(N, 3)`` arrays), after ``library``; ``(N, 4)`` float32.
    WGSL runs as a compute shader on the WebGPU adapter (or, without one, as HLSL does);
    HLSL is cross-compiled to GLSL and run on the GL device with the same textures;
    Metal runs on the CPU against the stand-in library."""
    if language not in LANGUAGES:
        raise ValueError(f"language is one of {', '.join(LANGUAGES)}; got {language!r}")
    textures, cubes = dict(textures or {}), dict(cubes or {})
    _check_resources(textures, cubes)
    if language == "glsl":
        return render_samples(library, call, inputs, textures=textures, cubes=cubes, name=name)
    n = sample_count(inputs)
    tools = target_tools(language)
    arrays = [np.asarray(v, np.float32) for v in inputs]
    textures32, cubes32 = _float32(textures), _float32(cubes)
    key = (language, code_text(library), call, arrays, textures32, cubes32)
    adapter = webgpu_adapter() if language == "wgsl" else None
    if isinstance(adapter, WebGPUAdapter):  # a WebGPU implementation runs it
        return memoised(
            "glrun.run_samples_webgpu",
            (adapter, key),
            lambda: run_wgsl_compute(library, call, arrays, textures32, cubes32, name),
            code=("glrun",),
        )
    if language == "msl":  # compiled and run on the CPU
        return with_tools(
            "run_samples_msl",
            tools,
            key,
            lambda: _run_samples(language, library, call, inputs, textures, cubes, name, n, tools),
        )
    return on_device(  # cross-compiled, then run on the GL device
        f"run_samples_{language}",
        (with_tools_key(tools), key),
        lambda: _run_samples(language, library, call, inputs, textures, cubes, name, n, tools),
    )


def _float32(arrays: Mapping[str, NDArray[np.floating]]) -> dict[str, NDArray[np.float32]]:
    return {k: np.asarray(v, np.float32) for k, v in arrays.items()}


def _run_samples(
    language: str,
    library: str,
    call: str,
    inputs: Sequence[NDArray[np.floating]],
    textures: Mapping[str, NDArray[np.float32]],
    cubes: Mapping[str, NDArray[np.float32]],
    name: str,
    n: int,
    tools: list[str],
) -> NDArray[np.float32]:
    with tempfile.TemporaryDirectory(prefix="shadefit-target-") as folder:
        root = Path(folder)
        if language == "msl":
            for letter, values in zip(_INPUT_NAMES, inputs, strict=False):
                np.asarray(values, np.float32).tofile(root / f"in_{letter}.bin")
            for key, image in textures.items():
                rgba(image).tofile(root / f"{key}.bin")
            for key, faces in cubes.items():
                rgba(faces).tofile(root / f"{key}.bin")
            source = _msl_samples(
                library,
                call,
                n,
                len(inputs),
                {k: (v.shape[0], v.shape[1]) for k, v in textures.items()},
                {k: v.shape[1] for k, v in cubes.items()},
            )
            _run_msl(source, root, tools, name)
            out = np.fromfile(root / "out.bin", np.float32)
            if out.shape != (4 * n,):
                raise ShaderCompileError(
                    f"{name}: the compiled Metal wrote {out.shape}", "", source
                )
            return out.reshape(n, 4)
        inputs_named = {f"sf_in_{a}": a for a in _INPUT_NAMES[: len(inputs)]}
        if language == "hlsl":
            source = _hlsl_samples(library, call, len(inputs), list(textures), list(cubes))
            glsl = _hlsl_to_glsl(source, root, tools, name)
            names = {
                f"SPIRV_Cross_Combined{key}SPIRV_Cross_DummySampler": key
                for key in [*inputs_named, *textures]
            } | {f"SPIRV_Cross_Combined{key}{key}_sampler": key for key in cubes}
        else:
            source, names = _wgsl_samples(library, call, len(inputs), list(textures), list(cubes))
            glsl = _wgsl_to_glsl(source, root, tools, name)
        glsl = _renamed(glsl, names, name)
        return render_sample_shader(
            glsl, inputs, textures=textures, cubes=cubes, name=f"{name}_{language}"
        )
