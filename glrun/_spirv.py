"""A deterministic static cost of a shader: its SPIR-V after optimisation.

The GLSL is compiled for Vulkan by glslangValidator (Debian: glslang-tools), optimised by
``spirv-opt -O`` (spirv-tools: inlining, constant folding, dead-code removal) and
disassembled by ``spirv-dis``; the instructions of the entry point are counted by class.
A whole-number exponent held in a constant, for instance, folds into the multiplies it
needs. Counts are per instruction (a ``vec3`` multiply is one) and per component.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from ._errors import ShaderCompileError, ToolMissingError
from ._source import error_lines, numbered

__all__ = ["SpirvCost", "spirv_cost"]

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
    validator, optimiser, disassembler = (_tool(t) for t in _TOOLS)
    with tempfile.TemporaryDirectory(prefix="shadefit-spirv-") as folder:
        root = Path(folder)
        (root / "cost.frag").write_text(source, encoding="utf-8")
        _run(
            [
                validator,
                "-V",
                "--target-env",
                "vulkan1.0",
                str(root / "cost.frag"),
                "-o",
                str(root / "cost.spv"),
            ],
            f"{name}: glslangValidator -V",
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
