"""A deterministic static cost of a shader: its SPIR-V after optimisation.

The GLSL is compiled for Vulkan by glslangValidator (Debian: glslang-tools), optimised by
``spirv-opt -O`` (spirv-tools: inlining, constant folding, dead-code removal) and
disassembled by ``spirv-dis``; the instructions of the entry point are counted by class.
A whole-number exponent held in a constant, for instance, folds into the multiplies it
needs. Counts are per instruction (a ``vec3`` multiply is one) and per component.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from shadefit.data.cache import cache_directory

from ._errors import ShaderCompileError, ToolMissingError
from ._source import error_lines, numbered

__all__ = [
    "DIVISION_WEIGHT",
    "TRANSCENDENTAL_WEIGHT",
    "SpirvCost",
    "spirv_cost",
    "spirv_cost_hlsl",
    "spirv_cost_samples",
]

#: Relative cost of the operation classes in :attr:`SpirvCost.weighted`: GPUs issue
#: transcendentals (and the reciprocal of a division) at a quarter of the arithmetic rate
#: or less (NVIDIA's SFU; AMD RDNA's transcendental unit).
DIVISION_WEIGHT = 4
TRANSCENDENTAL_WEIGHT = 4
#: Version of the on-disk cache layout (part of every key).
_CACHE_LAYOUT = 1

TOOL_TIMEOUT_S = 60
_TOOLS = {
    "glslangValidator": "glslang-tools",
    "spirv-opt": "spirv-tools",
    "spirv-dis": "spirv-tools",
}

_TRANSCENDENTAL = {
    "Exp",
    "Exp2",
    "Log",
    "Log2",
    "Pow",
    "Sqrt",
    "InverseSqrt",
    "Sin",
    "Cos",
    "Tan",
    "Asin",
    "Acos",
    "Atan",
    "Atan2",
    "Sinh",
    "Cosh",
    "Tanh",
}
_EXT_ARITHMETIC = {
    "FClamp",
    "FMax",
    "FMin",
    "FMix",
    "Fma",
    "FAbs",
    "FSign",
    "Floor",
    "Ceil",
    "Fract",
    "Round",
    "RoundEven",
    "Trunc",
    "Step",
    "SmoothStep",
    "SClamp",
    "UClamp",
    "SMax",
    "SMin",
    "UMax",
    "UMin",
    "SAbs",
    "Length",
    "Normalize",
    "Cross",
    "Distance",
    "Reflect",
}
_DIVISION = {"OpFDiv", "OpFRem", "OpFMod", "OpSDiv", "OpUDiv", "OpSRem", "OpSMod", "OpUMod"}
_ARITHMETIC_PREFIXES = (
    "OpFAdd",
    "OpFSub",
    "OpFMul",
    "OpFNegate",
    "OpIAdd",
    "OpISub",
    "OpIMul",
    "OpSNegate",
    "OpVectorTimesScalar",
    "OpMatrixTimes",
    "OpVectorTimesMatrix",
    "OpDot",
    "OpSelect",
    "OpFOrd",
    "OpFUnord",
    "OpIEqual",
    "OpINotEqual",
    "OpSLess",
    "OpSGreater",
    "OpULess",
    "OpUGreater",
    "OpBitwise",
    "OpShift",
    "OpLogical",
    "OpNot",
    "OpAny",
    "OpAll",
)
_LINE = re.compile(r"^\s*(?:%\S+\s*=\s*)?(Op\w+)\s*(%\S+)?(.*)$")


@dataclass(frozen=True)
class SpirvCost:
    """Instructions of the optimised entry point, by class, and their components."""

    instructions: int
    arithmetic: int
    division: int
    transcendental: int
    other: int
    arithmetic_components: int
    division_components: int
    transcendental_components: int

    @property
    def weighted(self) -> int:
        """One number to rank by: component operations, with divisions and
        transcendentals weighted by their quarter-rate throughput."""
        return (
            self.arithmetic_components
            + DIVISION_WEIGHT * self.division_components
            + TRANSCENDENTAL_WEIGHT * self.transcendental_components
        )

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise ToolMissingError(
            f"{name} is not installed (Debian: apt-get install {_TOOLS[name]}; "
            "`./dev` installs it when run as root)"
        )
    return path


def _run(argv: list[str], what: str, source: str) -> None:
    result = subprocess.run(
        argv, capture_output=True, text=True, timeout=TOOL_TIMEOUT_S, check=False
    )
    if result.returncode != 0:
        log = (result.stdout + result.stderr).strip()
        raise ShaderCompileError(
            f"{what} failed:\n{log}\n\n{numbered(source, error_lines(log))}", log, source
        )


def _widths(disassembly: str) -> dict[str, int]:
    """Component count of each SPIR-V type id (``%v3float`` → 3)."""
    widths: dict[str, int] = {}
    for line in disassembly.splitlines():
        match = re.match(r"\s*(%\S+) = OpType(Float|Int|Bool)\b", line)
        if match:
            widths[match.group(1)] = 1
        match = re.match(r"\s*(%\S+) = OpTypeVector (%\S+) (\d+)", line)
        if match:
            widths[match.group(1)] = int(match.group(3))
    return widths


def count_instructions(disassembly: str) -> SpirvCost:
    """Classify the instructions inside function bodies of a ``spirv-dis`` listing."""
    widths = _widths(disassembly)
    inside = False
    counts = dict.fromkeys(("arithmetic", "division", "transcendental", "other"), 0)
    components = dict.fromkeys(("arithmetic", "division", "transcendental"), 0)
    total = 0
    for line in disassembly.splitlines():
        match = _LINE.match(line)
        if not match:
            continue
        opcode, result_type, rest = match.groups()
        if opcode == "OpFunction":
            inside = True
            continue
        if opcode == "OpFunctionEnd":
            inside = False
            continue
        if not inside or opcode == "OpLabel":
            continue
        total += 1
        width = widths.get(result_type or "", 1)
        if opcode == "OpExtInst":
            operation = rest.split()[1] if len(rest.split()) > 1 else ""
            kind = (
                "transcendental"
                if operation in _TRANSCENDENTAL
                else "arithmetic"
                if operation in _EXT_ARITHMETIC
                else "other"
            )
        elif opcode in _DIVISION:
            kind = "division"
        elif opcode.startswith(_ARITHMETIC_PREFIXES):
            kind = "arithmetic"
        else:
            kind = "other"
        counts[kind] += 1
        if kind in components:
            components[kind] += width
    return SpirvCost(
        instructions=total,
        arithmetic=counts["arithmetic"],
        division=counts["division"],
        transcendental=counts["transcendental"],
        other=counts["other"],
        arithmetic_components=components["arithmetic"],
        division_components=components["division"],
        transcendental_components=components["transcendental"],
    )


def spirv_cost(library: str, expression: str, *, name: str = "shader") -> SpirvCost:
    """The cost of ``vec3 expression`` of ``float x`` given the GLSL ``library``
    (without a ``#version`` line, or with ``#version 450``), as a fragment shader."""
    for line in library.splitlines():
        if line.strip().startswith("#version") and not line.strip().startswith("#version 450"):
            raise ValueError(f"{name}: SPIR-V costs need GLSL 450 source; got {line.strip()!r}")
    body = "\n".join(l for l in library.splitlines() if not l.strip().startswith("#version"))
    source = (
        "#version 450\n"
        f"{body}\n"
        "layout(location = 0) in float x;\n"
        "layout(location = 0) out vec4 sf_out;\n"
        f"void main() {{ sf_out = vec4({expression}, 1.0); }}\n"
    )
    tools = [_tool(t) for t in _TOOLS]
    key = _cache_key(source, tools)
    cached = _cached(key)
    if cached is not None:
        return cached
    cost = _measure(source, tools, name)
    _store(key, cost)
    return cost


def spirv_cost_hlsl(library: str, expression: str, *, name: str = "shader") -> SpirvCost:
    """:func:`spirv_cost` of the HLSL ``float3 expression`` of ``float x`` given the
    HLSL ``library``: compiled by glslang's HLSL front end, optimised and counted alike,
    so the same function should cost the same in both languages."""
    source = (
        f"{library}\n"
        "float4 main(float x : TEXCOORD0) : SV_Target {\n"
        f"    return float4({expression}, 1.0);\n"
        "}\n"
    )
    tools = [_tool(t) for t in _TOOLS]
    key = _cache_key("hlsl\n" + source, tools)
    cached = _cached(key)
    if cached is not None:
        return cached
    cost = _measure(source, tools, name, hlsl=True)
    _store(key, cost)
    return cost


def spirv_cost_samples(
    language: str,
    library: str,
    call: str,
    *,
    inputs: int = 3,
    textures: Sequence[str] = (),
    cubes: Sequence[str] = (),
    name: str = "shader",
) -> SpirvCost:
    """The cost of ``call`` (a four-vector expression of the three-vector inputs ``a`` …
    and of the 2-D ``textures`` and the ``cubes``, as :func:`glrun.run_samples` writes
    it) after ``library``, in GLSL (450, for Vulkan) or HLSL (glslang's HLSL front end):
    the texture-reading functions of theses II and III, counted alike in both."""
    letters = "abcd"[:inputs]
    if language == "glsl":
        body = "\n".join(l for l in library.splitlines() if not l.strip().startswith("#version"))
        lines = ["#version 450", body]
        lines += [f"layout(location = {i}) in vec3 {v};" for i, v in enumerate(letters)]
        binding = 0
        for kind, keys in (("sampler2D", textures), ("samplerCube", cubes)):
            for key in keys:
                lines.append(f"layout(binding = {binding}) uniform {kind} {key};")
                binding += 1
        lines += ["layout(location = 0) out vec4 sf_out;", f"void main() {{ sf_out = {call}; }}"]
    elif language == "hlsl":
        lines = [library]
        lines += [f"Texture2D<float4> {key};" for key in textures]
        for key in cubes:
            lines += [f"TextureCube<float4> {key};", f"SamplerState {key}_sampler;"]
        arguments = ", ".join(f"float3 {v} : TEXCOORD{i}" for i, v in enumerate(letters))
        lines += [f"float4 main({arguments}) : SV_Target {{ return {call}; }}"]
    else:
        raise ValueError(f"SPIR-V costs are measured from glsl or hlsl; got {language!r}")
    source = "\n".join(lines) + "\n"
    tools = [_tool(t) for t in _TOOLS]
    key = _cache_key(f"{language}-samples\n{source}", tools)
    cached = _cached(key)
    if cached is not None:
        return cached
    cost = _measure(source, tools, name, hlsl=language == "hlsl")
    _store(key, cost)
    return cost


def _measure(source: str, tools: list[str], name: str, hlsl: bool = False) -> SpirvCost:
    validator, optimiser, disassembler = tools
    with tempfile.TemporaryDirectory(prefix="shadefit-spirv-") as folder:
        root = Path(folder)
        file = root / ("cost.hlsl" if hlsl else "cost.frag")
        file.write_text(source, encoding="utf-8")
        front = ["-D", "-S", "frag", "-e", "main"] if hlsl else []
        _run(
            [
                validator,
                *front,
                "-V",
                "--target-env",
                "vulkan1.0",
                str(file),
                "-o",
                str(root / "cost.spv"),
            ],
            f"{name}: glslangValidator -V" + (" -D (HLSL)" if hlsl else ""),
            source,
        )
        _run(
            [optimiser, "-O", str(root / "cost.spv"), "-o", str(root / "opt.spv")],
            f"{name}: spirv-opt -O",
            source,
        )
        result = subprocess.run(
            [disassembler, "--raw-id", str(root / "opt.spv")],
            capture_output=True,
            text=True,
            timeout=TOOL_TIMEOUT_S,
            check=True,
        )
    return count_instructions(result.stdout)


# Costs are deterministic in the source and the tools: cached by their hash, in memory
# and under ``spirv/`` of the cache folder (data.cache), so a second run starts no
# compiler for a shader it has measured.
_memory: dict[str, SpirvCost] = {}
_memory_lock = threading.Lock()


def _cache_folder() -> Path:
    return cache_directory("spirv")


def _cache_key(source: str, tools: list[str]) -> str:
    """The hash of the tools and of ``source`` without its comment lines (a provenance
    header names the command and the date; the SPIR-V does not depend on them)."""
    digest = hashlib.sha256(f"layout {_CACHE_LAYOUT}\n".encode())
    for tool in tools:  # a changed tool (upgrade) is a changed key
        stat = os.stat(tool)
        digest.update(f"{tool} {stat.st_size} {stat.st_mtime_ns}\n".encode())
    code = [line for line in source.splitlines() if not line.lstrip().startswith("//")]
    digest.update("\n".join(code).encode("utf-8"))
    return digest.hexdigest()


def _cached(key: str) -> SpirvCost | None:
    with _memory_lock:
        if key in _memory:
            return _memory[key]
    try:
        values = json.loads((_cache_folder() / f"{key}.json").read_text(encoding="utf-8"))
        cost = SpirvCost(**{f.name: int(values[f.name]) for f in fields(SpirvCost)})
    except (OSError, ValueError, KeyError, TypeError):
        return None  # absent or unreadable: measure again
    with _memory_lock:
        _memory[key] = cost
    return cost


def _store(key: str, cost: SpirvCost) -> None:
    with _memory_lock:
        _memory[key] = cost
    folder = _cache_folder()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(
            "w", dir=folder, prefix=f".{key}.", suffix=".tmp", delete=False, encoding="utf-8"
        ) as handle:
            json.dump(cost.as_dict(), handle)
        os.replace(handle.name, folder / f"{key}.json")
    except OSError:
        pass  # a read-only or full cache folder costs time, not correctness
