"""Benchmark: exact Fresnel throughput and the spectral RGB curve (issue 2's targets).

    .venv/bin/python benchmarks/bench_fresnel.py [--samples 10000000] [--out FILE]

Reports medians over repeats, measured in one run, and the ratio JAX / NumPy; writes
the figures as JSON (default benchmarks/results_fresnel.json). Targets: float32 JAX under
jit at least 20x the throughput of the straightforward NumPy complex implementation on
10^7 samples; the RGB curve of one metal at 1,000 angles under 10 ms warm.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

import fresnel


def numpy_complex_reflectance(c: np.ndarray, n: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The straightforward implementation: complex amplitudes in NumPy (complex64)."""
    eta = (n + 1j * k).astype(np.complex64)
    root = np.sqrt(eta * eta - (1 - c * c))
    rs = (c - root) / (c + root)
    rp = (eta * eta * c - root) / (eta * eta * c + root)
    return ((np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2).astype(np.float32)


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=10_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default=str(Path(__file__).with_name("results_fresnel.json")))
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    count = args.samples
    c = rng.uniform(0, 1, count).astype(np.float32)
    n = rng.uniform(0.05, 3, count).astype(np.float32)
    k = rng.uniform(0, 8, count).astype(np.float32)

    jitted = jax.jit(fresnel.conductor_reflectance)
    c_dev, n_dev, k_dev = (jax.device_put(v) for v in (c, n, k))
    jitted(c_dev, n_dev, k_dev).block_until_ready()  # compile
    jax_s = median_seconds(lambda: jitted(c_dev, n_dev, k_dev).block_until_ready(), args.repeats)
    numpy_s = median_seconds(lambda: numpy_complex_reflectance(c, n, k), max(3, args.repeats // 2))
    agree = float(
        np.max(np.abs(np.asarray(jitted(c_dev, n_dev, k_dev)) - numpy_complex_reflectance(c, n, k)))
    )

    gold = fresnel.load_metal("Au").constants
    settings = fresnel.ColourSettings()
    angles = np.cos(np.linspace(0, np.pi / 2, 1000))
    sampled = gold.resample(settings.grid)
    fresnel.rgb_reflectance(gold, angles, settings)  # warm: compile, colour tables
    curve_s = median_seconds(lambda: fresnel.rgb_reflectance(gold, angles, settings), 50)
    curve_sampled_s = median_seconds(lambda: fresnel.rgb_reflectance(sampled, angles, settings), 50)

    results = {
        "machine": {
            "cpu": platform.processor() or platform.machine(),
            "cores": os.cpu_count(),
            "jax": jax.__version__,
            "jax_backend": jax.default_backend(),
            "numpy": np.__version__,
        },
        "samples": count,
        "jax_float32_jit_s": jax_s,
        "numpy_complex64_s": numpy_s,
        "jax_samples_per_s": count / jax_s,
        "numpy_samples_per_s": count / numpy_s,
        "speedup_jax_over_numpy": numpy_s / jax_s,
        "max_abs_difference_jax_numpy": agree,
        "rgb_curve_1000_angles_ms": curve_s * 1e3,
        "rgb_curve_1000_angles_presampled_ms": curve_sampled_s * 1e3,
    }
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"exact Fresnel, {count:.0e} float32 samples (median of {args.repeats}):")
    print(f"  JAX jit   {jax_s * 1e3:8.1f} ms  ({count / jax_s / 1e6:6.1f} M/s)")
    print(f"  NumPy     {numpy_s * 1e3:8.1f} ms  ({count / numpy_s / 1e6:6.1f} M/s)")
    print(f"  speed-up  {numpy_s / jax_s:8.1f}x   (max |JAX - NumPy| = {agree:.2e})")
    print(
        f"RGB curve of Au at 1000 angles, warm: {curve_s * 1e3:.2f} ms "
        f"({curve_sampled_s * 1e3:.2f} ms pre-resampled)"
    )


if __name__ == "__main__":
    main()
