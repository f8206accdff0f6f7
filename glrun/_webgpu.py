"""Running a WGSL call over sample inputs on a real WebGPU implementation: wgpu-native
(through wgpu-py), the implementation behind Firefox and Bevy, as a compute shader.

On a machine without a GPU, wgpu finds Mesa's lavapipe (Debian's
``mesa-vulkan-drivers``: a Vulkan driver on llvmpipe) and reports an adapter
``llvmpipe``, backend Vulkan. Where no adapter is found (the package or its loader
missing) :func:`webgpu_adapter` says why, and :func:`glrun.run_samples` falls back to
naga's translation to GLSL on the GL device, saying so in the row it produces.

The wrapper (:func:`compute_wrapper`) is the fragment wrapper of the naga path turned
into a compute entry point: sample ``i`` reads its inputs from storage buffers
(``array<vec4<f32>>``, the three-vectors padded to four) and writes its four-vector to
``sf_out[i]``; 2-D textures are ``texture_2d<f32>`` (rgba32float, read with
``textureLoad``), cube maps ``texture_cube<f32>`` beside a nearest, clamped,
non-filtering ``<cube>_sampler`` (what GL's nearest cube filtering reads), bound in a
layout that declares them unfilterable (rgba32float is not filterable in core WebGPU).
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._errors import ShaderCompileError
from ._samples import INPUTS

__all__ = [
    "WORKGROUP",
    "WebGPUAdapter",
    "compute_wrapper",
    "rgba",
    "run_wgsl_compute",
    "webgpu_adapter",
]

#: Invocations a workgroup; samples are dispatched in groups of this many along x.
WORKGROUP = 64
#: Workgroups along one dimension at most (WebGPU's maxComputeWorkgroupsPerDimension).
MAX_GROUPS = 65535
_INPUT_NAMES = tuple(letter for _, letter in INPUTS)  # the GLSL runner's, a … d


@dataclass(frozen=True)
class WebGPUAdapter:
    """The adapter wgpu chose: its device and backend, and wgpu-py's version."""

    device: str
    backend: str
    adapter_type: str
    description: str
    wgpu_version: str

    def describe(self) -> str:
        """``wgpu 0.32.0 (wgpu-native), llvmpipe (LLVM 15.0.6, 256 bits), Vulkan``."""
        return f"wgpu {self.wgpu_version} (wgpu-native), {self.device}, {self.backend}"


@dataclass(frozen=True)
class _NoAdapter:
    reason: str


@functools.cache
def _open() -> tuple[Any, Any, WebGPUAdapter] | _NoAdapter:
    try:
        import wgpu  # type: ignore[import-untyped]
    except ImportError as error:
        return _NoAdapter(f"wgpu-py is not installed ({error})")
    if not os.environ.get("XDG_RUNTIME_DIR"):
        # The Vulkan loader's window-system code complains on stderr without one; a
        # compute-only device needs none, so a private empty folder quiets it.
        quiet = tempfile.mkdtemp(prefix="shadefit-xdg-")
        atexit.register(shutil.rmtree, quiet, True)
        os.environ["XDG_RUNTIME_DIR"] = quiet
    try:
        # Vulkan alone: wgpu's GLES backend would make its own EGL context current on
        # this thread, under the GL device's (whose next program then fails to link).
        from wgpu.backends.wgpu_native.extras import (  # type: ignore[import-untyped]
            set_instance_extras,
        )

        set_instance_extras(backends=["Vulkan"])
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
        if adapter is None:
            return _NoAdapter("wgpu found no adapter; on Debian install mesa-vulkan-drivers")
        device = adapter.request_device_sync()
    except Exception as error:  # wgpu raises its own errors, and RuntimeError
        return _NoAdapter(
            f"wgpu found no adapter ({type(error).__name__}: {error}); on Debian install "
            "mesa-vulkan-drivers (lavapipe, Vulkan on the CPU)"
        )
    info = adapter.info
    described = WebGPUAdapter(
        str(info.get("device") or info.get("vendor") or "unknown"),
        str(info.get("backend_type", "unknown")),
        str(info.get("adapter_type", "unknown")),
        str(info.get("description", "")),
        str(wgpu.__version__),
    )
    return wgpu, device, described


def webgpu_adapter() -> WebGPUAdapter | str:
    """The WebGPU adapter this process runs WGSL on, or why there is none (a sentence)."""
    opened = _open()
    if isinstance(opened, _NoAdapter):
        return opened.reason
    return opened[2]


def compute_wrapper(
    library: str, call: str, inputs: int, textures: Sequence[str], cubes: Sequence[str]
) -> tuple[str, list[tuple[str, str]]]:
    """The WGSL compute shader of ``call`` over the samples after ``library``, and its
    bindings in order (name, kind: ``input``, ``output``, ``texture``, ``cube``,
    ``sampler``), all in group 0."""
    lines = [library, ""]
    bindings: list[tuple[str, str]] = []

    def bind(name: str, kind: str, declaration: str) -> None:
        lines.append(f"@group(0) @binding({len(bindings)}) var{declaration};")
        bindings.append((name, kind))

    for letter in _INPUT_NAMES[:inputs]:
        bind(f"sf_in_{letter}", "input", f"<storage, read> sf_in_{letter}: array<vec4<f32>>")
    bind("sf_out", "output", "<storage, read_write> sf_out: array<vec4<f32>>")
    for key in textures:
        bind(key, "texture", f" {key}: texture_2d<f32>")
    for key in cubes:
        bind(key, "cube", f" {key}: texture_cube<f32>")
        bind(f"{key}_sampler", "sampler", f" {key}_sampler: sampler")
    lines += [
        f"@compute @workgroup_size({WORKGROUP})",
        "fn main(@builtin(global_invocation_id) sf_coord: vec3<u32>) {",
        "    let i = sf_coord.x;",
        "    if (i >= arrayLength(&sf_out)) {",
        "        return;",
        "    }",
        *(f"    let {a} = sf_in_{a}[i].xyz;" for a in _INPUT_NAMES[:inputs]),
        f"    sf_out[i] = {call};",
        "}",
    ]
    return "\n".join(lines) + "\n", bindings


def rgba(array: NDArray[np.floating]) -> NDArray[np.float32]:
    """Texels as RGBA float32, as GL reads a texture of fewer channels (A = 1): ``(h, w)``
    or ``(6, n, n)`` is one channel, ``(..., c)`` with ``c`` ≤ 4 has ``c``."""
    data = np.asarray(array, np.float32)
    if data.ndim == 2 or (data.ndim == 3 and data.shape[-1] > 4):
        data = data[..., None]
    out = np.zeros((*data.shape[:-1], 4), np.float32)
    out[..., 3] = 1.0
    out[..., : data.shape[-1]] = data
    return np.ascontiguousarray(out)


def _padded(values: NDArray[np.floating]) -> NDArray[np.float32]:
    out = np.zeros((len(values), 4), np.float32)
    out[:, :3] = np.asarray(values, np.float32).reshape(len(values), 3)
    return out


def run_wgsl_compute(
    library: str,
    call: str,
    inputs: Sequence[NDArray[np.floating]],
    textures: Mapping[str, NDArray[np.float32]],
    cubes: Mapping[str, NDArray[np.float32]],
    name: str,
) -> NDArray[np.float32]:
    """``call`` (a WGSL ``vec4<f32>`` expression of ``a`` … ``d``, the ``textures`` and
    the ``cubes`` with their ``<cube>_sampler``) for every sample, after the WGSL
    ``library``, as a compute shader on the WebGPU adapter; ``(N, 4)`` float32. A
    shader wgpu rejects raises :class:`ShaderCompileError` with its message."""
    opened = _open()
    if isinstance(opened, _NoAdapter):
        raise RuntimeError(opened.reason)
    wgpu, device, _ = opened
    n = len(inputs[0])
    if -(-n // WORKGROUP) > MAX_GROUPS:
        raise ValueError(f"at most {MAX_GROUPS * WORKGROUP} samples a dispatch, got {n}")
    source, bindings = compute_wrapper(library, call, len(inputs), list(textures), list(cubes))
    usage = wgpu.BufferUsage
    storage = usage.STORAGE | usage.COPY_SRC
    out_buffer = device.create_buffer(size=16 * n, usage=storage)
    inputs_by_name = {f"sf_in_{a}": v for a, v in zip(_INPUT_NAMES, inputs, strict=False)}
    layout_entries: list[dict[str, Any]] = []
    group_entries: list[dict[str, Any]] = []
    compute = wgpu.ShaderStage.COMPUTE
    for binding, (key, kind) in enumerate(bindings):
        if kind == "input":
            buffer = device.create_buffer_with_data(
                data=_padded(inputs_by_name[key]).tobytes(), usage=usage.STORAGE
            )
            layout = {"buffer": {"type": wgpu.BufferBindingType.read_only_storage}}
            resource: Any = {"buffer": buffer, "offset": 0, "size": buffer.size}
        elif kind == "output":
            layout = {"buffer": {"type": wgpu.BufferBindingType.storage}}
            resource = {"buffer": out_buffer, "offset": 0, "size": out_buffer.size}
        elif kind == "texture":
            data = rgba(textures[key])
            texture = _texture(wgpu, device, data[None], "2d")
            layout = {
                "texture": {
                    "sample_type": wgpu.TextureSampleType.unfilterable_float,
                    "view_dimension": wgpu.TextureViewDimension.d2,
                }
            }
            resource = texture.create_view(dimension=wgpu.TextureViewDimension.d2)
        elif kind == "cube":
            data = rgba(cubes[key])
            texture = _texture(wgpu, device, data, "cube")
            layout = {
                "texture": {
                    "sample_type": wgpu.TextureSampleType.unfilterable_float,
                    "view_dimension": wgpu.TextureViewDimension.cube,
                }
            }
            resource = texture.create_view(dimension=wgpu.TextureViewDimension.cube)
        else:  # the cube's sampler
            layout = {"sampler": {"type": wgpu.SamplerBindingType.non_filtering}}
            resource = device.create_sampler(
                mag_filter="nearest",
                min_filter="nearest",
                mipmap_filter="nearest",
                address_mode_u="clamp-to-edge",
                address_mode_v="clamp-to-edge",
                address_mode_w="clamp-to-edge",
            )
        layout_entries.append({"binding": binding, "visibility": compute, **layout})
        group_entries.append({"binding": binding, "resource": resource})
    try:
        module = device.create_shader_module(label=name, code=source)
        group_layout = device.create_bind_group_layout(entries=layout_entries)
        pipeline = device.create_compute_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[group_layout]),
            compute={"module": module, "entry_point": "main"},
        )
    except Exception as error:  # wgpu's GPUValidationError and friends
        message = f"{name}: wgpu rejected the WGSL:\n{error}"
        raise ShaderCompileError(message, str(error), source) from None
    group = device.create_bind_group(layout=group_layout, entries=group_entries)
    encoder = device.create_command_encoder()
    compute_pass = encoder.begin_compute_pass()
    compute_pass.set_pipeline(pipeline)
    compute_pass.set_bind_group(0, group)
    compute_pass.dispatch_workgroups(-(-n // WORKGROUP), 1, 1)
    compute_pass.end()
    device.queue.submit([encoder.finish()])
    out = np.frombuffer(device.queue.read_buffer(out_buffer), np.float32)
    return out.reshape(n, 4).copy()


def _texture(wgpu: Any, device: Any, layers: NDArray[np.float32], kind: str) -> Any:
    """An rgba32float texture of ``layers`` ``(L, h, w, 4)`` (one layer, or a cube's six
    faces +X, −X, +Y, −Y, +Z, −Z), texel row 0 first, as GL uploads them."""
    count, height, width = layers.shape[:3]
    texture = device.create_texture(
        size=(width, height, count),
        format=wgpu.TextureFormat.rgba32float,
        usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST,
        dimension="2d",
        texture_binding_view_dimension="cube" if kind == "cube" else "2d",
    )
    device.queue.write_texture(
        {"texture": texture, "mip_level": 0, "origin": (0, 0, 0)},
        np.ascontiguousarray(layers),
        {"offset": 0, "bytes_per_row": 16 * width, "rows_per_image": height},
        (width, height, count),
    )
    return texture
