"""Running a GLSL function over NumPy arrays by transform feedback; float32 back.

Each output is written as ``vec4(value, 1.0)``-style with a sentinel component that
must read back as exactly 1.0: all-zero results (the silent failure of a context with no
framebuffer bound, or a pass the driver dropped) are caught instead of returned.
"""

from __future__ import annotations

import re
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._context import gl_context
from ._memo import code_text, on_device
from ._source import es_header, split_version

__all__ = ["SilentFailureError", "Timing", "evaluate", "time_evaluation"]

_NAME = re.compile(r"^[a-z_][a-z0-9_]*$")
_WIDTH = {"float": 1, "vec2": 2, "vec3": 3}


class SilentFailureError(RuntimeError):
    """The GPU returned without error but did not write the results."""


def _program_source(
    library: str, outputs: Mapping[str, str], inputs: Mapping[str, int], output_type: str
) -> str:
    version, body = split_version(library)
    head = es_header(version)
    declarations = [f"in float {name};" for name in inputs]
    declarations += [f"out vec4 {name};" for name in outputs]
    width = _WIDTH[output_type]
    pad = ", ".join(["0.0"] * (3 - width))
    assignments = [
        f"    {name} = vec4({expression}{', ' + pad if pad else ''}, 1.0);"
        for name, expression in outputs.items()
    ]
    return "\n".join([*head, body, "", *declarations, "void main() {", *assignments, "}", ""])


def evaluate(
    library: str,
    outputs: Mapping[str, str],
    inputs: Mapping[str, NDArray[np.float32] | NDArray[np.float64]],
    *,
    output_type: str = "vec3",
    name: str = "shader",
) -> dict[str, NDArray[np.float32]]:
    """Evaluate GLSL expressions over arrays on the GPU.

    ``library`` is GLSL source (functions, constants; its ``#version`` line, if any, is
    used); ``outputs`` maps an output name to an expression in the ``inputs``' names
    (each input a 1-D float32 array, one value per evaluation); the result maps each
    output name to a float32 array ``(N,)`` or ``(N, width)``.
    """
    if output_type not in _WIDTH:
        raise ValueError(f"`output_type` must be one of {', '.join(_WIDTH)}; got {output_type!r}")
    for label in (*inputs, *outputs):
        if not _NAME.match(label):
            raise ValueError(f"input and output names must match [a-z_][a-z0-9_]*; got {label!r}")
    arrays = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in inputs.items()}
    counts = {a.shape for a in arrays.values()}
    if len(counts) != 1 or len(next(iter(counts))) != 1 or next(iter(counts))[0] == 0:
        raise ValueError(f"inputs must be 1-D arrays of one non-zero length; got {counts}")
    return on_device(
        "evaluate",
        (code_text(library), dict(outputs), arrays, output_type),
        lambda: _evaluate(library, outputs, arrays, output_type, name),
    )


def _evaluate(
    library: str,
    outputs: Mapping[str, str],
    arrays: Mapping[str, NDArray[np.float32]],
    output_type: str,
    name: str,
) -> dict[str, NDArray[np.float32]]:
    count = next(iter(arrays.values())).shape[0]
    context = gl_context()
    ctx = context.ctx
    source = _program_source(library, outputs, {k: 1 for k in arrays}, output_type)
    program = context.program(name, source, varyings=tuple(outputs))
    buffers = [ctx.buffer(a.tobytes()) for a in arrays.values()]
    out = ctx.buffer(reserve=count * 16 * len(outputs))
    try:
        content = [(b, "f", n) for b, n in zip(buffers, arrays, strict=True)]
        vao = ctx.vertex_array(program, content)
        try:
            context.reset()
            vao.transform(out, mode=ctx.POINTS, vertices=count)
            context.check(f"running {name}")
            data = np.frombuffer(out.read(), dtype=np.float32).reshape(count, len(outputs), 4)
        finally:
            vao.release()
    finally:
        out.release()
        for b in buffers:
            b.release()
    if not np.all(data[..., 3] == 1.0):
        missing = int(np.count_nonzero(data[..., 3] != 1.0))
        raise SilentFailureError(
            f"{name}: {missing} of {data[..., 3].size} results were not written on "
            f"{context.info.renderer} (no framebuffer bound, or the pass was dropped)"
        )
    width = _WIDTH[output_type]
    return {
        key: (data[:, i, 0] if width == 1 else data[:, i, :width]).copy()
        for i, key in enumerate(outputs)
    }


@dataclass(frozen=True)
class Timing:
    """Seconds per pass, by GL timer query and by the wall clock around pass + glFinish."""

    query_s: NDArray[np.float64]
    wall_s: NDArray[np.float64]
    evaluations: int  # per pass

    @property
    def per_evaluation_s(self) -> float:
        """Median seconds per evaluation, from the timer query on a GPU and from the wall
        clock on a software renderer, whose timer queries do not cover shader execution
        (llvmpipe: 0.09 ms by query against 13.6 ms by the clock for 10^6 Schlick calls)."""
        source = self.wall_s if gl_context().info.software else self.query_s
        return float(np.median(source)) / self.evaluations

    @property
    def clock(self) -> str:
        return "wall clock + glFinish" if gl_context().info.software else "GL_TIME_ELAPSED"


def time_evaluation(
    library: str,
    expression: str,
    inputs: Mapping[str, NDArray[np.float32] | NDArray[np.float64]],
    *,
    repeats: int = 7,
    calls_per_element: int = 16,
    name: str = "shader",
) -> Timing:
    """Time the vec3 ``expression`` of the ``inputs`` on the GPU: each pass evaluates it
    ``calls_per_element`` times per element (at inputs shifted by multiples of the golden
    ratio, modulo 1, so nothing is hoisted out of the loop), after an untimed warm-up."""
    if repeats < 1 or calls_per_element < 1:
        raise ValueError("`repeats` and `calls_per_element` must be at least 1")
    arrays = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in inputs.items()}
    count = len(next(iter(arrays.values())))
    names = list(arrays)
    parameters = ", ".join(f"float {n}" for n in names)
    shifted = ", ".join(f"fract({n} + float(sf_i) * 0.618034)" for n in names)
    timed_library = (
        f"{library}\nvec3 sf_timed({parameters}) {{ return {expression}; }}\n"
        f"vec3 sf_timed_loop({parameters}) {{\n    vec3 sum = vec3(0.0);\n"
        f"    for (int sf_i = 0; sf_i < {calls_per_element}; ++sf_i) "
        f"sum += sf_timed({shifted});\n    return sum;\n}}\n"
    )
    call = f"sf_timed_loop({', '.join(names)})"
    context = gl_context()
    ctx = context.ctx
    source = _program_source(timed_library, {"sf_value": call}, {k: 1 for k in arrays}, "vec3")
    program = context.program(name, source, varyings=("sf_value",))
    buffers = [ctx.buffer(a.tobytes()) for a in arrays.values()]
    out = ctx.buffer(reserve=count * 16)
    vao = ctx.vertex_array(program, [(b, "f", n) for b, n in zip(buffers, arrays, strict=True)])
    query = ctx.query(time=True)
    by_query, by_clock = [], []
    try:
        context.reset()
        vao.transform(out, mode=ctx.POINTS, vertices=count)  # warm-up
        ctx.finish()
        for _ in range(repeats):
            start = time.perf_counter()
            with query:
                vao.transform(out, mode=ctx.POINTS, vertices=count)
                ctx.finish()
            by_clock.append(time.perf_counter() - start)
            by_query.append(query.elapsed * 1e-9)
        context.check(f"timing {name}")
        if not np.all(np.frombuffer(out.read(), dtype=np.float32).reshape(count, 4)[:, 3] == 1):
            raise SilentFailureError(f"{name}: the timed pass wrote nothing")
    finally:
        for resource in (vao, out, *buffers):
            resource.release()
    return Timing(np.asarray(by_query), np.asarray(by_clock), count * calls_per_element)
