"""Benchmark: exact Fresnel throughput against NumPy and a C ceiling, and the spectral
RGB curve (issues 2 and 10).

    .venv/bin/python benchmarks/bench_fresnel.py [--samples 10000000] [--out FILE]

On 10^7 float32 samples over the ranges the README states (cos θ uniform on [0, 1],
n log-uniform on [0.01, 10], k 0 for a tenth of the samples and log-uniform on
[1e-6, 100] for the rest), in interleaved rounds so that machine load hits every
contestant alike (medians of the rounds):

- JAX: :func:`fresnel.conductor_reflectance` under ``jit``, float32;
- NumPy: the straightforward complex-amplitude implementation, complex64;
- C: the same formula (benchmarks/conductor.c), compiled here by ``cc -O3 -ffast-math``
  and again with ``-march=native`` (XLA also targets the host CPU), one thread, called
  through ctypes; skipped, with the reason, where no compiler exists.

Each contestant's max abs error is measured against a float64 complex-amplitude NumPy
evaluation (an independent algorithm) on the first 10^6 samples. Figures go to
benchmarks/results_fresnel.json.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import platform
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

from shadefit import fresnel

HERE = Path(__file__).parent
#: Samples on which the errors against the float64 reference are measured.
ACCURACY_SAMPLES = 1_000_000
C_FLAGS = {"c_O3_fast_math": ["-O3", "-ffast-math"]}
C_FLAGS["c_O3_fast_math_native"] = [*C_FLAGS["c_O3_fast_math"], "-march=native"]


def numpy_complex_reflectance(c: np.ndarray, n: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The straightforward implementation: complex amplitudes in NumPy (complex64)."""
    eta = (n + 1j * k).astype(np.complex64)
    root = np.sqrt(eta * eta - (1 - c * c))
    rs = (c - root) / (c + root)
    rp = (eta * eta * c - root) / (eta * eta * c + root)
    return ((np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2).astype(np.float32)


def reference(c: np.ndarray, n: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Complex amplitudes in float64 (Born & Wolf §1.5.2)."""
    eta = n.astype(np.float64) + 1j * k.astype(np.float64)
    cos = c.astype(np.float64)
    root = np.sqrt(eta * eta - (1 - cos * cos))
    rs = (cos - root) / (cos + root)
    rp = (eta * eta * cos - root) / (eta * eta * cos + root)
    return (np.abs(rs) ** 2 + np.abs(rp) ** 2) / 2


def compile_c(folder: str) -> tuple[dict[str, Callable[..., None]], str | None]:
    """The C contestants, or the reason there are none."""
    compiler = shutil.which("cc")
    if compiler is None:
        return {}, "no C compiler (`cc`) on PATH"
    contestants = {}
    for name, flags in C_FLAGS.items():
        library = Path(folder) / f"{name}.so"
        subprocess.run(
            [compiler, *flags, "-shared", "-fPIC", "-o", str(library), str(HERE / "conductor.c")],
            check=True,
        )
        function = ctypes.CDLL(str(library)).conductor_reflectance
        pointer = ctypes.POINTER(ctypes.c_float)
        function.argtypes = [pointer, pointer, pointer, pointer, ctypes.c_size_t]
        function.restype = None
        contestants[name] = function
    return contestants, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=10_000_000)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", default=str(HERE / "results_fresnel.json"))
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    count = args.samples
    c = rng.uniform(0, 1, count).astype(np.float32)
    n = np.exp(rng.uniform(np.log(0.01), np.log(10), count)).astype(np.float32)
    k = np.exp(rng.uniform(np.log(1e-6), np.log(100), count))
    k = np.where(rng.random(count) < 0.1, 0.0, k).astype(np.float32)

    jitted = jax.jit(fresnel.conductor_reflectance)
    c_dev, n_dev, k_dev = (jax.device_put(v) for v in (c, n, k))
    outputs: dict[str, np.ndarray] = {}

    def run_jax() -> None:
        outputs["jax"] = jitted(c_dev, n_dev, k_dev).block_until_ready()

    def run_numpy() -> None:
        outputs["numpy"] = numpy_complex_reflectance(c, n, k)

    contestants: dict[str, Callable[[], None]] = {"jax": run_jax, "numpy": run_numpy}
    with tempfile.TemporaryDirectory() as folder:
        compiled, c_skipped = compile_c(folder)
        out = np.empty(count, np.float32)
        pointer = ctypes.POINTER(ctypes.c_float)
        for name, function in compiled.items():

            def run_c(function: Callable[..., None] = function, name: str = name) -> None:
                function(
                    c.ctypes.data_as(pointer),
                    n.ctypes.data_as(pointer),
                    k.ctypes.data_as(pointer),
                    out.ctypes.data_as(pointer),
                    count,
                )
                outputs[name] = out.copy()

            contestants[name] = run_c
        for run in contestants.values():  # warm-up: compile, page in
            run()
        times: dict[str, list[float]] = {name: [] for name in contestants}
        for _ in range(args.rounds):
            for name, run in contestants.items():
                start = time.perf_counter()
                run()
                times[name].append(time.perf_counter() - start)
    truth = reference(c[:ACCURACY_SAMPLES], n[:ACCURACY_SAMPLES], k[:ACCURACY_SAMPLES])
    seconds = {name: statistics.median(v) for name, v in times.items()}
    errors = {
        name: float(np.max(np.abs(np.asarray(values[:ACCURACY_SAMPLES], np.float64) - truth)))
        for name, values in outputs.items()
    }

    gold = fresnel.load_metal("Au").constants
    settings = fresnel.ColourSettings()
    angles = np.cos(np.linspace(0, np.pi / 2, 1000))
    sampled = gold.resample(settings.grid)
    fresnel.rgb_reflectance(gold, angles, settings)  # warm: compile, colour tables
    curve = [0.0] * 50
    for index in range(50):
        start = time.perf_counter()
        fresnel.rgb_reflectance(gold, angles, settings)
        curve[index] = time.perf_counter() - start
    fresnel.rgb_reflectance(sampled, angles, settings)

    results = {
        "machine": {
            "cpu": platform.processor() or platform.machine(),
            "cores": len(os.sched_getaffinity(0)),
            "jax": jax.__version__,
            "jax_backend": jax.default_backend(),
            "numpy": np.__version__,
        },
        "samples": count,
        "rounds": args.rounds,
        "ranges": "cos uniform [0, 1]; n log-uniform [0.01, 10]; k 0 (10 %) or "
        "log-uniform [1e-6, 100]",
        "median_s": seconds,
        "samples_per_s": {name: count / s for name, s in seconds.items()},
        "max_abs_error_vs_float64_complex": errors,
        "ratio_jax_to_numpy": seconds["numpy"] / seconds["jax"],
        "ratio_jax_to_c": {name: seconds[name] / seconds["jax"] for name in compiled},
        "c_skipped": c_skipped,
        "rgb_curve_1000_angles_ms": statistics.median(curve) * 1e3,
    }
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"exact Fresnel, {count:.0e} float32 samples, median of {args.rounds} rounds:")
    for name, s in seconds.items():
        print(
            f"  {name:24} {s * 1e3:8.1f} ms  ({count / s / 1e6:7.1f} M/s)  "
            f"max abs error {errors[name]:.2e}"
        )
    print(f"  JAX / NumPy: {seconds['numpy'] / seconds['jax']:.1f}x")
    for name in compiled:
        print(f"  JAX / {name}: {seconds[name] / seconds['jax']:.2f}x")
    if c_skipped:
        print(f"  C skipped: {c_skipped}")
    print(f"RGB curve of Au at 1000 angles, warm: {results['rgb_curve_1000_angles_ms']:.2f} ms")


if __name__ == "__main__":
    main()
