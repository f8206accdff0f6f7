"""Thesis IV's image (DESIGN.md "IV."): the GPU marks the (pixel, VPL) pairs whose
unoccluded contribution exceeds τ of the pixel's total; the CPU traces shadow rays with
Embree for the marked pairs only, batch by batch, while the GPU marks the next batch
(a worker thread: Embree releases the GIL while it traces; moderngl holds it while the
driver draws, so only Embree's part overlaps the GPU's). Unmarked pairs are

- ``unoccluded``: added without a shadow ray (the thesis; biased bright by at most the
  unmarked sum, per pixel);
- ``ward``: added times the visible share (per channel) of the pixel's traced pairs (Ward 1991,
  "Adaptive shadow testing for ray tracing": the untested lights are assumed as
  visible as the tested ones; no rays are added, and a pixel without a traced pair
  counts as visible);
- ``drop``: left out (biased dark by at most the unmarked sum);
- ``skip``: traced with probability 1 − p and divided by it, else left out (unbiased:
  pbrt-v2's instant global illumination integrator skips shadow rays this way);
- ``ratio``: one in ``stride`` traced (interleaved: VPL index plus a random offset per
  pixel), and the rest of the unmarked sum scaled by their visible share, for the VPLs
  on lights and those of bounces apart (Ward's estimate from a sample of the unmarked
  pairs themselves: biased, consistent, and it keeps the shadows that ``unoccluded``
  fills in).

τ = 0 traces every pair whose float64 contribution is non-zero (the GPU's float32 test
would miss grazing pairs whose cosine rounds to zero); τ = 1 marks none.

The full-visibility image (every non-zero pair traced, on the CPU alone) is the
reference the threshold's bias is measured against.
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit._progress import fraction

from ._gather import GBuffer, pair_contributions, pixel_blocks
from ._gpu import BATCH, LIBRARY, GpuFunctions, mark_pass, total_pass, vpl_texture
from ._pairs import PairBlock
from ._paths import Vpls
from ._scene import VplScene
from ._visibility import Visibility, shadow_rays

__all__ = [
    "KINDS",
    "MODES",
    "PAIR_CHUNK",
    "Settings",
    "VplImage",
    "full_visibility",
    "nonzero_pairs",
    "render",
]

F64 = NDArray[np.float64]
#: How unmarked pairs are treated.
MODES = ("unoccluded", "ward", "drop", "skip", "ratio")
#: (pixel, VPL) pairs at most in one CPU step (bounds its memory: ~200 bytes a pair).
PAIR_CHUNK = 1 << 18
#: The kinds of VPL a ``ratio`` estimate keeps apart: on a light, or left by a bounce.
KINDS = ("light", "bounce")


@dataclass(frozen=True)
class Settings:
    """One candidate's knobs: τ (share of a pixel's total above which a pair gets a
    shadow ray, in [0, 1]), ε (the clamp on |x − y|², m², ≥ 0), the mode and its
    parameter: ``skip``'s probability p in [0, 1], ``ratio``'s stride (a whole number
    ≥ 1: one unmarked pair in ``stride`` is traced)."""

    tau: float
    epsilon: float
    mode: str = "unoccluded"
    p: float = 0.0
    stride: int = 1

    def __post_init__(self) -> None:
        if not 0.0 <= self.tau <= 1.0:
            raise ValueError(f"τ lies in [0, 1]; got {self.tau}")
        if not (self.epsilon >= 0.0 and np.isfinite(self.epsilon)):
            raise ValueError(f"ε is finite and ≥ 0; got {self.epsilon}")
        if self.mode not in MODES:
            raise ValueError(f"mode is one of {', '.join(MODES)}; got {self.mode!r}")
        if not 0.0 <= self.p <= 1.0:
            raise ValueError(f"p lies in [0, 1]; got {self.p}")
        if isinstance(self.stride, bool) or not isinstance(self.stride, int) or self.stride < 1:
            raise ValueError(f"the stride is a whole number ≥ 1; got {self.stride!r}")

    @property
    def label(self) -> str:
        if self.mode == "skip":
            return f"τ={self.tau:g} skip:{self.p:g}"
        if self.mode == "ratio":
            return f"τ={self.tau:g} ratio:{self.stride}"
        return f"τ={self.tau:g} {self.mode}"


@dataclass(frozen=True)
class VplImage:
    """A VPL image: RGB radiance per pixel (float64), the shadow rays traced per pixel,
    the unmarked pairs' RGB sum per pixel (the bound on the thesis's bias), and the
    seconds spent: on the GPU's passes, on the CPU's batches, and in all."""

    radiance: F64  # (P, 3)
    traced: NDArray[np.int64]  # (P,)
    unmarked: F64  # (P, 3)
    pairs: int  # non-zero (pixel, VPL) pairs: the shadow rays of full visibility
    gpu_seconds: float
    cpu_seconds: float
    wall_seconds: float

    @property
    def rays(self) -> int:
        return int(self.traced.sum())

    @property
    def saved(self) -> float:
        """The share of full visibility's shadow rays not traced."""
        return 1.0 - self.rays / self.pairs if self.pairs else 1.0


def _traced_sum(
    scene: VplScene,
    gbuffer: GBuffer,
    vpls: Vpls,
    pixel: NDArray[np.int64],
    vpl: NDArray[np.int64],
    epsilon: float,
    weight: float = 1.0,
) -> tuple[F64, F64, NDArray[np.int64]]:
    """Per pixel over the pairs ``(pixel[j], vpl[j])``: ``Σ c·V·weight``, ``Σ c·weight``
    (unoccluded) and the shadow rays traced (:func:`shadow_rays`)."""
    count = len(gbuffer.position)
    visible = np.zeros((count, 3))
    unoccluded = np.zeros((count, 3))
    traced = np.zeros(count, np.int64)
    for start in range(0, len(pixel), PAIR_CHUNK):
        p, v = pixel[start : start + PAIR_CHUNK], vpl[start : start + PAIR_CHUNK]
        x, y = gbuffer.position[p], vpls.position[v]
        c = pair_contributions(
            x, gbuffer.normal[p], gbuffer.albedo[p], y, vpls.normal[v], vpls.power[v], epsilon
        )
        live = c.max(axis=1) > 0
        p, c, x, y = p[live], c[live] * weight, x[live], y[live]
        seen = shadow_rays(scene, x, y)
        for channel in range(3):  # in pair order, as np.add.at would, and faster
            visible[:, channel] += np.bincount(p[seen], c[seen, channel], minlength=count)
            unoccluded[:, channel] += np.bincount(p, c[:, channel], minlength=count)
        traced += np.bincount(p, minlength=count)
    return visible, unoccluded, traced


@dataclass
class _Sums:
    """One batch's sums per pixel ``(P, 3)``: of the traced pairs, visible (``skip``'s
    weighted) and unoccluded (marked only); of the GPU's unmarked pairs; of the sampled
    unmarked pairs of ``ratio``, unoccluded and visible; the rays per pixel."""

    kind: int
    visible: F64
    tested: F64
    unmarked: F64
    sampled: F64
    sampled_visible: F64
    traced: NDArray[np.int64]
    seconds: float = 0.0


def _cpu_batch(
    scene: VplScene,
    gbuffer: GBuffer,
    vpls: Vpls,
    first: int,
    end: int,
    kind: int,
    unmarked: NDArray[np.float32],
    marks: NDArray[np.int64],
    settings: Settings,
    offsets: NDArray[np.int64],
    seed: int,
) -> _Sums:
    """One batch's shadow rays (marked pairs; for ``skip`` and ``ratio`` some unmarked
    ones too) and sums."""
    started = time.perf_counter()
    k = np.arange(BATCH)
    in_batch = (first + k < end)[None]
    if settings.tau == 0.0:  # every pair (the float64 gather skips the zero ones)
        bits = in_batch & gbuffer.valid[:, None]
        unmarked = np.zeros_like(unmarked)
    else:
        bits = ((marks[:, None] >> k[None]) & 1).astype(bool) & in_batch
    pixel, slot = np.nonzero(bits)
    visible, tested, traced = _traced_sum(
        scene, gbuffer, vpls, pixel, first + slot, settings.epsilon
    )
    count = len(gbuffer.position)
    sampled = np.zeros((count, 3))
    sampled_visible = np.zeros((count, 3))
    rest = ~bits & in_batch & gbuffer.valid[:, None]
    if settings.mode == "skip" and settings.p < 1.0:
        rng = np.random.default_rng([seed, first])
        pixel, slot = np.nonzero(rest & (rng.random(rest.shape) >= settings.p))
        more, _, rays = _traced_sum(
            scene, gbuffer, vpls, pixel, first + slot, settings.epsilon, 1.0 / (1.0 - settings.p)
        )
        visible += more
        traced += rays
    elif settings.mode == "ratio":
        index = first + k[None] + offsets[:, None]
        pixel, slot = np.nonzero(rest & (index % settings.stride == 0))
        sampled_visible, sampled, rays = _traced_sum(
            scene, gbuffer, vpls, pixel, first + slot, settings.epsilon
        )
        traced += rays
    return _Sums(
        kind,
        visible,
        tested,
        unmarked.astype(np.float64),
        sampled,
        sampled_visible,
        traced,
        time.perf_counter() - started,
    )


def _accumulate(sums: dict[int, _Sums], part: _Sums) -> None:
    """Add a batch's sums to its kind's (the same order in every path)."""
    if part.kind not in sums:
        sums[part.kind] = part
        return
    into = sums[part.kind]
    for name in ("visible", "tested", "unmarked", "sampled", "sampled_visible", "traced"):
        setattr(into, name, getattr(into, name) + getattr(part, name))
    into.seconds += part.seconds


def _share(visible: F64, total: F64, fallback: F64 | float) -> F64:
    """``visible / total`` per pixel and channel ``(P, 3)`` in [0, 1], ``fallback``
    where the total is zero."""
    share = np.where(total > 0, visible / np.where(total > 0, total, 1.0), fallback)
    return np.clip(share, 0.0, 1.0)


def _combine(parts: list[_Sums], mode: str) -> tuple[F64, F64]:
    """The image and the unmarked sum from each kind's sums, by the mode."""
    visible = sum((p.visible for p in parts), np.zeros_like(parts[0].visible))
    tested = sum((p.tested for p in parts), np.zeros_like(visible))
    unmarked = sum((p.unmarked for p in parts), np.zeros_like(visible))
    if mode == "unoccluded":
        return visible + unmarked, unmarked
    if mode == "ward":
        return visible + unmarked * _share(visible, tested, 1.0), unmarked
    if mode == "ratio":
        # Per kind: the sampled pairs as traced, the rest of the unmarked sum scaled by
        # the sampled pairs' visible share (the traced pairs' where none was sampled).
        overall = _share(visible, tested, 1.0)
        image = visible.copy()
        for kind in range(len(KINDS)):
            for p in parts:
                if p.kind == kind:
                    unsampled = np.maximum(p.unmarked - p.sampled, 0.0)
                    image += p.sampled_visible + unsampled * _share(
                        p.sampled_visible, p.sampled, overall
                    )
        return image, unmarked
    return visible, unmarked  # drop; skip (its kept unmarked pairs are in ``visible``)


def render(
    scene: VplScene,
    gbuffer: GBuffer,
    vpls: Vpls,
    settings: Settings,
    *,
    seed: int = 0,
    parallel: bool = True,
    functions: GpuFunctions = LIBRARY,
    pairs: int | None = None,
) -> VplImage:
    """The VPL image of ``vpls`` at the G-buffer's pixels under ``settings``: the GPU's
    passes on this thread, the CPU's shadow rays on a worker thread (``parallel``: each
    batch as soon as it is marked; else after the GPU's last batch, the serial path).
    The VPLs on lights go first and the bounces' after, each kind in batches of its
    own. ``pairs`` is full visibility's ray count (:func:`nonzero_pairs`, counted here
    when not given, outside the timed work)."""
    started = time.perf_counter()
    order = np.argsort(vpls.depth > 0, kind="stable")
    vpls = vpls.take(order)
    lights = int(np.count_nonzero(vpls.depth == 0))
    ranges = [
        (kind, a, b) for kind, (a, b) in enumerate(((0, lights), (lights, len(vpls)))) if b > a
    ]
    offsets = np.random.default_rng([seed, 1]).integers(0, settings.stride, len(gbuffer.position))
    texture = vpl_texture(vpls)
    gpu = time.perf_counter()
    total = total_pass(functions, gbuffer, texture, settings.epsilon)
    gpu_seconds = time.perf_counter() - gpu
    marked: list[tuple[int, int, int, NDArray[np.float32], NDArray[np.int64]]] = []
    futures: list[Future[_Sums]] = []
    with ThreadPoolExecutor(1) as pool:
        try:
            for kind, start, end in ranges:
                for first in range(start, end, BATCH):
                    gpu = time.perf_counter()
                    unmarked, marks = mark_pass(
                        functions,
                        gbuffer,
                        texture,
                        total,
                        first,
                        end,
                        settings.epsilon,
                        settings.tau,
                    )
                    gpu_seconds += time.perf_counter() - gpu
                    batch = (first, end, kind, unmarked, marks)
                    if parallel:
                        futures.append(
                            pool.submit(
                                _cpu_batch, scene, gbuffer, vpls, *batch, settings, offsets, seed
                            )
                        )
                    else:
                        marked.append(batch)
            sums: dict[int, _Sums] = {}
            for future in futures:  # in batch order, as the serial path: the same sums
                _accumulate(sums, future.result())
        except BaseException:  # Ctrl-C, SIGTERM: the queued batches are not run
            pool.shutdown(cancel_futures=True)
            raise
    for batch in marked:
        _accumulate(sums, _cpu_batch(scene, gbuffer, vpls, *batch, settings, offsets, seed))
    parts = [sums[kind] for kind in sorted(sums)]
    radiance, unmarked_sum = _combine(parts, settings.mode)  # in batch order: repeatable
    traced = sum((p.traced for p in parts), np.zeros(len(gbuffer.position), np.int64))
    cpu_seconds = sum(p.seconds for p in parts)
    wall = time.perf_counter() - started
    if pairs is None:
        pairs = nonzero_pairs(gbuffer, vpls, settings.epsilon)
    return VplImage(radiance, traced, unmarked_sum, pairs, gpu_seconds, cpu_seconds, wall)


def nonzero_pairs(gbuffer: GBuffer, vpls: Vpls, epsilon: float) -> int:
    """How many (pixel, VPL) pairs contribute at all (full visibility's shadow rays)."""
    valid = np.flatnonzero(gbuffer.valid)
    blocks = pixel_blocks(gbuffer, vpls, epsilon, valid)
    return sum(int(np.count_nonzero(c.max(axis=2) > 0)) for _, c in blocks)


def full_visibility(
    scene: VplScene,
    gbuffer: GBuffer,
    vpls: Vpls,
    epsilon: float,
    prefixes: tuple[int, ...],
    visibility: Visibility | None = None,
) -> dict[int, VplImage]:
    """Every non-zero pair traced, for each prefix of ``prefixes`` (VPL counts, each a
    ``len(vpls.first(n))``), in one pass over the VPLs: the image of the first ``m``
    VPLs with their powers as ``vpls`` has them (rescale by the prefix's paths).
    ``visibility`` (:meth:`Visibility.of` ``gbuffer`` and ``vpls``) keeps every ray's
    answer, for :func:`sweep` to read."""
    if visibility is not None:
        visibility.check(gbuffer, vpls)
    valid = np.flatnonzero(gbuffer.valid)
    count = len(gbuffer.position)
    step = max(1, PAIR_CHUNK // max(len(valid), 1))
    radiance = np.zeros((count, 3))
    traced = np.zeros(count, np.int64)
    out: dict[int, VplImage] = {}
    started = time.perf_counter()
    marks = sorted(set(prefixes))
    if not marks or marks[0] < 1 or marks[-1] > len(vpls):
        raise ValueError(f"prefixes lie in 1 … {len(vpls)}; got {prefixes}")
    done = 0
    for end in marks:
        for start in range(done, end, step):
            stop = min(start + step, end)
            block = PairBlock.of(
                scene, gbuffer, vpls, np.arange(start, stop), valid, epsilon, visibility
            )
            part = np.zeros((len(valid), 3))
            rays = np.zeros(len(valid), np.int64)
            block.add(part, np.zeros_like(part), rays, block.live)
            radiance[valid] += part
            traced[valid] += rays
            fraction(stop, marks[-1])
        done = end
        seconds = time.perf_counter() - started
        out[end] = VplImage(
            radiance.copy(),
            traced.copy(),
            np.zeros((count, 3)),
            int(traced.sum()),
            0.0,
            seconds,
            seconds,
        )
    return out
