"""Every candidate setting of thesis IV at one VPL set in one pass (DESIGN.md "IV."):
the images :func:`render` gives each, with the work they share done once.

A run measures many settings (τ × mode) of each VPL set. Rendered one by one, each
repeats the GPU's total pass, marks every batch again for a τ another setting already
marked, and evaluates and traces the same (pixel, VPL) pairs again on the CPU. The sweep
runs the total pass once, the mark pass once per batch and distinct τ > 0 (on this
thread, as :func:`render`), and per batch on a worker thread evaluates every pair's
contribution once, traces (or reads from a :class:`Visibility`) each pair's shadow ray
once, and forms every setting's sums from them: the marked pairs, ``skip``'s and
``ratio``'s unmarked ones, in the pair order :func:`render` adds them in. So each image
is :func:`render`'s for that setting (the same pairs, the same rays, the same sums; equal
to the last bit while a batch has at most :data:`PAIR_CHUNK` pairs, and to rounding
beyond, where the two add their chunks in other bounds), and its ``rays`` are the
shadow rays :func:`render` would trace; only the seconds are not per setting: the
sweep's are in :class:`Sweep`.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shadefit._progress import fraction

from ._gather import GBuffer
from ._gpu import BATCH, LIBRARY, GpuFunctions, mark_pass, total_pass, vpl_texture
from ._pairs import PairBlock
from ._paths import Vpls
from ._render import (
    KINDS,
    PAIR_CHUNK,
    Settings,
    VplImage,
    _accumulate,
    _combine,
    _Sums,
    nonzero_pairs,
)
from ._scene import VplScene
from ._visibility import Visibility

__all__ = ["Sweep", "sweep"]

F64 = NDArray[np.float64]
#: Batches marked ahead of the CPU at most (each holds its marks and, once summed, every
#: setting's sums: the bound on the sweep's memory).
MAX_PENDING = 4


@dataclass(frozen=True)
class Sweep:
    """Each setting's image (in the order asked; their seconds NaN: not per setting) and
    the sweep's seconds: the GPU's passes, the CPU's batches, and in all."""

    images: tuple[VplImage, ...]
    gpu_seconds: float
    cpu_seconds: float
    wall_seconds: float


def sweep(
    scene: VplScene,
    gbuffer: GBuffer,
    vpls: Vpls,
    settings: Sequence[Settings],
    *,
    seed: int = 0,
    functions: GpuFunctions = LIBRARY,
    pairs: int | None = None,
    visibility: Visibility | None = None,
) -> Sweep:
    """:func:`render`'s image of ``vpls`` under each of ``settings`` (one ε for all),
    with ``seed`` as :func:`render` takes it. ``visibility`` (of ``gbuffer`` and
    ``vpls`` or a set they are a prefix of) answers the shadow rays it holds; the others
    are traced (and kept in it). ``pairs``: full visibility's ray count, counted here
    when not given."""
    started = time.perf_counter()
    if not settings:
        raise ValueError("a sweep needs at least one setting")
    epsilons = {s.epsilon for s in settings}
    if len(epsilons) != 1:
        raise ValueError(f"a sweep's settings share one ε; got {sorted(epsilons)}")
    (epsilon,) = epsilons
    if visibility is not None:
        visibility.check(gbuffer, vpls)
    order = np.argsort(vpls.depth > 0, kind="stable")
    ordered = vpls.take(order)
    lights = int(np.count_nonzero(ordered.depth == 0))
    ranges = [
        (kind, a, b) for kind, (a, b) in enumerate(((0, lights), (lights, len(vpls)))) if b > a
    ]
    count = len(gbuffer.position)
    offsets = [np.random.default_rng([seed, 1]).integers(0, s.stride, count) for s in settings]
    texture = vpl_texture(ordered)
    gpu = time.perf_counter()
    total = total_pass(functions, gbuffer, texture, epsilon)
    gpu_seconds = time.perf_counter() - gpu
    taus = sorted({s.tau for s in settings if s.tau > 0})
    pending: deque[Future[tuple[list[_Sums], float]]] = deque()
    sums: list[dict[int, _Sums]] = [{} for _ in settings]
    cpu_seconds = 0.0

    def take_oldest() -> None:  # in batch order, as render adds them
        nonlocal cpu_seconds
        parts, seconds = pending.popleft().result()
        cpu_seconds += seconds
        for into, part in zip(sums, parts, strict=True):
            _accumulate(into, part)

    with ThreadPoolExecutor(1) as pool:
        try:
            for kind, start, end in ranges:
                for first in range(start, end, BATCH):
                    gpu = time.perf_counter()
                    marks = {
                        tau: mark_pass(functions, gbuffer, texture, total, first, end, epsilon, tau)
                        for tau in taus
                    }
                    gpu_seconds += time.perf_counter() - gpu
                    batch = _Batch(scene, gbuffer, ordered, order, first, end, kind, visibility)
                    pending.append(pool.submit(_batch, batch, marks, settings, offsets, seed))
                    fraction(min(first + BATCH, end), len(vpls))  # VPLs marked
                    while pending and (pending[0].done() or len(pending) > MAX_PENDING):
                        take_oldest()
            while pending:
                take_oldest()
        except BaseException:  # Ctrl-C, SIGTERM: the queued batches are not run
            pool.shutdown(cancel_futures=True)
            raise
    if pairs is None:
        pairs = nonzero_pairs(gbuffer, vpls, epsilon)
    images = []
    for setting, kinds in zip(settings, sums, strict=True):
        parts = [kinds[kind] for kind in sorted(kinds)]
        radiance, unmarked = _combine(parts, setting.mode)
        traced = sum((p.traced for p in parts), np.zeros(count, np.int64))
        images.append(VplImage(radiance, traced, unmarked, pairs, math.nan, math.nan, math.nan))
    return Sweep(tuple(images), gpu_seconds, cpu_seconds, time.perf_counter() - started)


@dataclass(frozen=True)
class _Batch:
    """A batch's VPLs ``first`` to ``end`` (exclusive, at most :data:`BATCH`) of
    ``vpls`` (lights first, then bounces: ``order`` maps them to the set's own order,
    :class:`Visibility`'s), of kind ``kind`` (an index into :data:`KINDS`)."""

    scene: VplScene
    gbuffer: GBuffer
    vpls: Vpls
    order: NDArray[np.int64]
    first: int
    end: int
    kind: int
    visibility: Visibility | None


def _batch(
    batch: _Batch,
    marks: dict[float, tuple[NDArray[np.float32], NDArray[np.int64]]],
    settings: Sequence[Settings],
    offsets: Sequence[NDArray[np.int64]],
    seed: int,
) -> tuple[list[_Sums], float]:
    """Every setting's sums over one batch (the pairs :func:`render`'s ``_cpu_batch``
    takes, summed per pixel in its order), and the seconds it took. The batch's pairs
    are laid out ``(VPLs, pixels)``, so each setting's are a mask of them, and the sums of
    the marked pairs are formed once per τ."""
    started = time.perf_counter()
    gbuffer, vpls, first = batch.gbuffer, batch.vpls, batch.first
    count = len(gbuffer.position)
    valid = gbuffer.valid
    width = min(BATCH, batch.end - first)
    assert 0 < width <= BATCH and len(KINDS) > batch.kind
    slots = np.arange(width)
    # skip's draws are of the whole batch, as render draws them (the same for every p).
    skips = any(s.mode == "skip" and s.p < 1.0 for s in settings)
    draws = np.random.default_rng([seed, first]).random((count, BATCH)) if skips else None
    out = [_empty(batch.kind, count) for _ in settings]
    for i, s in enumerate(settings):
        if s.tau > 0:
            out[i].unmarked = marks[s.tau][0].astype(np.float64)
    rows = max(1, PAIR_CHUNK // width)
    for low in range(0, count, rows):
        high = min(low + rows, count)
        pairs = PairBlock.of(
            batch.scene,
            gbuffer,
            vpls,
            first + slots,
            np.arange(low, high),
            settings[0].epsilon,
            batch.visibility,
            batch.order[first + slots],
        )
        here = slice(low, high)
        good = np.broadcast_to(valid[None, here], pairs.live.shape)
        marked_at = {0.0: good} | {
            tau: ((bits[None, here] >> slots[:, None]) & 1).astype(bool)
            for tau, (_, bits) in marks.items()
        }
        rest_at = {tau: ~marked & good for tau, marked in marked_at.items()}
        marked_sums = {}
        for tau in {s.tau for s in settings}:
            sums = (
                np.zeros((high - low, 3)),
                np.zeros((high - low, 3)),
                np.zeros(high - low, np.int64),
            )
            pairs.add(*sums, marked_at[tau])
            marked_sums[tau] = sums
        for i, s in enumerate(settings):
            into = out[i]
            visible, tested, traced = marked_sums[s.tau]
            into.visible[here] += visible
            into.tested[here] += tested
            into.traced[here] += traced
            rest = rest_at[s.tau]
            if s.mode == "skip" and s.p < 1.0:
                assert draws is not None
                more = np.zeros((high - low, 3))
                pairs.add(
                    more,
                    np.zeros_like(more),
                    into.traced[here],
                    rest & (draws[here, :width].T >= s.p),
                    1.0 / (1.0 - s.p),
                )
                into.visible[here] += more
            elif s.mode == "ratio":
                index = (first + slots)[:, None] + offsets[i][None, here]
                pairs.add(
                    into.sampled_visible[here],
                    into.sampled[here],
                    into.traced[here],
                    rest & (index % s.stride == 0),
                )
    return out, time.perf_counter() - started


def _empty(kind: int, count: int) -> _Sums:
    def zeros() -> F64:
        return np.zeros((count, 3))

    return _Sums(kind, zeros(), zeros(), zeros(), zeros(), zeros(), np.zeros(count, np.int64))
