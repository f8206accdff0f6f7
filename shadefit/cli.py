"""The ``shadefit`` command line.

Imports are lazy: ``shadefit --help`` answers without loading JAX, colour-science or the
refractiveindex.info database. Exit status: 0 on success; 1 when a budget is breached
(``run``, ``gate``); 2 for input shadefit checked and refused (unknown metal or model,
bad file, bad option) or when a run cannot happen (no GL, a missing tool), with the
reason on stderr and nothing written; 130 on SIGINT (Ctrl-C) and 143 on SIGTERM, after
removing what the run had begun to write (earlier outputs stay as they were); 70
(EX_SOFTWARE) for anything else, which is a bug in shadefit: its traceback is printed.
Every output path is checked before the work (shadefit/_outputs.py).
"""

from __future__ import annotations

import argparse
import io
import json
import shlex
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__

if TYPE_CHECKING:
    from shadefit import fresnel
from shadefit.data.options import (
    COLOUR_SPACE_NAMES,
    DEFAULT_ILLUMINANT,
    FIT_METHODS,
    FIT_SAMPLES,
    GLSL_VERSIONS,
    MAX_FIT_SAMPLES,
    MODEL_NAMES,
    OBSERVER_NAMES,
    OUT_OF_GAMUT_POLICIES,
    SHADER_TARGETS,
    WEIGHTINGS,
)

EXIT_OK = 0
EXIT_BREACH = 1
EXIT_BAD_INPUT = 2
EXIT_CRASH = 70
#: 128 + the signal's number, as shells report a process the signal ended.
EXIT_INTERRUPTED = 128 + 2
EXIT_TERMINATED = 128 + 15


#: Upper bounds of the counts a user may ask for (memory and time grow with them).
MAX_ANGLES = 1 << 20
MAX_REPEATS = 1000


class UsageError(Exception):
    """A command-line value shadefit refuses (exit 2)."""


def _choice_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    flag: str,
    choices: tuple[str, ...],
    what: str,
) -> None:
    """``flag`` taking one of ``choices`` (data.options), the first the default."""
    parser.add_argument(
        flag, choices=choices, default=choices[0], help=f"{what} (default: {choices[0]})"
    )


def _colour_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("colour")
    _choice_option(group, "--space", COLOUR_SPACE_NAMES, "linear RGB working space")
    group.add_argument(
        "--illuminant",
        default=DEFAULT_ILLUMINANT,
        help=f"CIE illuminant (default: {DEFAULT_ILLUMINANT})",
    )
    _choice_option(group, "--observer", OBSERVER_NAMES, "colour-matching functions")


def _settings(args: argparse.Namespace) -> fresnel.ColourSettings:
    from shadefit import fresnel

    return fresnel.ColourSettings(
        space=args.space, illuminant=args.illuminant, observer=args.observer
    )


def _emit_all(pairs: Sequence[tuple[str | None, str | bytes]], replace: bool = True) -> None:
    """Write each ``(path, content)`` (a None or ``-`` path: standard output), all or
    none (shadefit/_outputs.py). The paths were checked before the work (main), the
    ownership of existing files included; here they are resolved again."""
    from ._outputs import Output, write_outputs

    outputs = [(Output.check(path or "-", replace=replace), content) for path, content in pairs]
    write_outputs(outputs)
    for output, _ in outputs:
        if output.given != "-":
            print(f"wrote {output.given}", file=sys.stderr)


def _emit(text: str | bytes, out: str | None) -> None:
    _emit_all([(out, text)])


def _format_rgb(rgb: Sequence[float]) -> str:
    return " ".join(f"{v:6.4f}" for v in rgb)


def _metals_rows(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np

    from shadefit import fresnel

    settings = _settings(args)
    grid = settings.grid
    metals = []
    args.say("reading the refractiveindex.info database")
    for key, entry in fresnel.registry().items():
        args.say(f"F0 of {key}")
        datasets = fresnel.metal_datasets(key)
        chosen = datasets[entry.dataset]
        f0 = fresnel.rgb_reflectance(chosen, 1.0, settings)
        row: dict[str, Any] = {
            "key": key,
            "name": entry.name,
            "dataset": entry.dataset,
            "range_nm": list(chosen.range_nm),
            "f0_rgb": f0.tolist(),
            "out_of_gamut": fresnel.out_of_gamut(f0),
            "citation": f"{entry.citation}, doi:{entry.doi}",
        }
        if args.all_datasets:
            others = []
            covered = []
            for name, constants in datasets.items():
                item: dict[str, Any] = {"dataset": name, "range_nm": list(constants.range_nm)}
                if constants.covers(grid.start_nm, grid.end_nm):
                    rgb = fresnel.rgb_reflectance(constants, 1.0, settings)
                    item["f0_rgb"] = rgb.tolist()
                    item["out_of_gamut"] = fresnel.out_of_gamut(rgb)
                    covered.append(rgb)
                else:
                    item["f0_rgb"] = None
                    item["note"] = f"does not cover {grid.start_nm:g}-{grid.end_nm:g} nm"
                item["citation"] = constants.citation
                others.append(item)
            stack = np.asarray(covered)
            row["datasets"] = others
            row["f0_spread_rgb"] = (stack.max(axis=0) - stack.min(axis=0)).tolist()
            row["datasets_covering_grid"] = len(covered)
        metals.append(row)
    return {"shadefit_version": __version__, "colour": settings.describe(), "metals": metals}


def _cmd_metals(args: argparse.Namespace) -> int:
    table = _metals_rows(args)
    if args.format == "json":
        _emit(json.dumps(table, indent=2) + "\n", args.out)
        return EXIT_OK
    out = io.StringIO()
    colour = table["colour"]
    print(
        f"shadefit metals: F0 = reflectance at normal incidence in {colour['space_name']}, "
        f"{colour['illuminant']}, "
        f"{colour['observer']}; * = out of gamut",
        file=out,
    )
    print(
        f"{'key':4} {'dataset':10} {'range nm':>12}  {'F0 r      g      b':20}  citation", file=out
    )
    for row in table["metals"]:
        lo, hi = row["range_nm"]
        flag = "*" if row["out_of_gamut"] else " "
        print(
            f"{row['key']:4} {row['dataset']:10} {lo:5.0f}-{hi:<6.0f} "
            f"{_format_rgb(row['f0_rgb'])}{flag}  {row['citation']}",
            file=out,
        )
        if args.all_datasets:
            for item in row["datasets"]:
                lo, hi = item["range_nm"]
                rgb = (
                    _format_rgb(item["f0_rgb"]) + ("*" if item.get("out_of_gamut") else " ")
                    if item["f0_rgb"]
                    else f"({item['note']})"
                )
                print(f"     @{item['dataset']:<20} {lo:8.1f}-{hi:<9.1f} {rgb}", file=out)
            print(
                f"     spread of F0 over {row['datasets_covering_grid']} datasets covering "
                f"the grid: {_format_rgb(row['f0_spread_rgb'])}",
                file=out,
            )
    _emit(out.getvalue(), args.out)
    return EXIT_OK


def _cmd_curve(args: argparse.Namespace) -> int:
    import numpy as np

    from shadefit import fresnel

    if not 2 <= args.angles <= MAX_ANGLES:
        raise UsageError(f"`--angles` must lie in [2, {MAX_ANGLES}], got {args.angles}")
    settings = _settings(args)
    constants = fresnel.load_material(args.metal).constants
    theta = np.linspace(0.0, 90.0, args.angles)
    cos_theta = np.clip(np.cos(np.radians(theta)), 0.0, 1.0)
    cos_theta[-1] = 0.0
    if args.spectral:
        sampled = constants.resample(settings.grid)
        values = fresnel.spectral_reflectance(sampled, cos_theta)
        columns = [f"R_{w:g}nm" for w in sampled.wavelength_nm]
    else:
        values = fresnel.rgb_reflectance(constants, cos_theta, settings)
        columns = ["r", "g", "b"]
    meta = {
        "material": constants.name,
        "source": constants.source,
        "citation": constants.citation,
        "colour": settings.describe(),
        "shadefit_version": __version__,
    }
    if args.format == "csv":
        out = io.StringIO()
        for key, value in meta.items():
            print(f"# {key}: {json.dumps(value) if isinstance(value, dict) else value}", file=out)
        print(",".join(["theta_deg", "cos_theta", *columns]), file=out)
        for t, c, row in zip(theta, cos_theta, values, strict=True):
            print(",".join([f"{t:.6g}", f"{c:.17g}", *(f"{v:.17g}" for v in row)]), file=out)
        _emit(out.getvalue(), args.out)
    elif args.format == "json":
        payload = {
            **meta,
            "theta_deg": theta.tolist(),
            "cos_theta": cos_theta.tolist(),
            "columns": columns,
            "values": values.tolist(),
        }
        _emit(json.dumps(payload, indent=1) + "\n", args.out)
    else:
        if args.out in (None, "-"):
            raise UsageError("`--format png` needs `--out FILE.png`")
        _emit(_plot_curve(theta, values, columns, meta, args.spectral), args.out)
    return EXIT_OK


def _plot_curve(
    theta: Any, values: Any, columns: list[str], meta: dict[str, Any], spectral: bool
) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    if spectral:
        image = ax.imshow(
            values.T,
            origin="lower",
            aspect="auto",
            cmap="magma",
            extent=(theta[0], theta[-1], 0, values.shape[1]),
        )
        ticks = range(0, len(columns), max(1, len(columns) // 8))
        ax.set_yticks([t + 0.5 for t in ticks], [columns[t][2:] for t in ticks])
        ax.set_ylabel("wavelength")
        fig.colorbar(image, ax=ax, label="reflectance")
    else:
        for index, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            ax.plot(theta, values[:, index], color=colour, label=columns[index])
        ax.set_ylabel(f"reflectance ({meta['colour']['space_name']})")
        ax.legend()
        ax.grid(alpha=0.3)
    ax.set_xlabel("incidence angle θ (degrees)")
    ax.set_title(f"{meta['material']}: exact spectral Fresnel", fontsize=10)
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", metadata={"Software": f"shadefit {__version__}"})
    plt.close(fig)
    return buffer.getvalue()


def _split(text: str, what: str) -> list[str]:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise UsageError(f"`{what}` needs at least one name (comma-separated), got {text!r}")
    if len(set(items)) != len(items):
        raise UsageError(f"`{what}` names something twice: {text!r}")
    return items


def _cmd_glsl(args: argparse.Namespace) -> int:
    # Validate every name before any fitting, so that a bad request writes nothing.
    from shadefit import fits, fresnel

    models = _split(args.model, "--model")
    target = args.target or f"glsl{args.glsl}"
    for name in models:
        fits.model(name)
        if target.startswith("glsl") and target[4:] not in fits.MODEL_TARGETS[name]:
            raise UsageError(f"model {name!r} is not available for GLSL {target[4:]}")
    if not 8 <= args.samples <= MAX_FIT_SAMPLES:
        raise UsageError(f"`--samples` must lie in [8, {MAX_FIT_SAMPLES}], got {args.samples}")
    metals = [fresnel.load_material(spec) for spec in _split(args.metals, "--metals")]
    names: dict[str, str] = {}
    for metal in metals:
        identifier = fits.FittedMetal(metal, ()).identifier
        if identifier in names:
            raise UsageError(
                f"{metal.label} and {names[identifier]} both become the GLSL name "
                f"{identifier!r}; request one of them"
            )
        names[identifier] = metal.label
    settings = _settings(args)
    wanted = models + (["f82"] if args.format == "materialx" and "f82" not in models else [])
    fitted = []
    for metal in metals:
        args.say(f"fitting {', '.join(wanted)} to {metal.label}")
        fits_of = fits.fit_models(
            metal, wanted, args.method, "rgb", settings, args.weighting, args.samples
        )
        fitted.append(fits.FittedMetal(metal, tuple(fits_of)))
    provenance = fits.Provenance(
        command=args.command_line,
        settings=settings,
        method=args.method,
        weighting=args.weighting,
        samples=args.samples,
        version=__version__,
    )
    if args.format == "json":
        text = fits.emit_json(fitted, provenance, args.out_of_gamut)
    elif args.format == "materialx":
        pairs = [fits.openpbr_metal(m.metal, settings, args.out_of_gamut) for m in fitted]
        for item, pair in zip(fitted, pairs, strict=True):
            args.say(f"{item.metal.label}: OpenPBR pair {pair.describe()}")
        text = fits.emit_materialx(fitted, provenance, args.out_of_gamut, pairs)
    else:
        text = fits.emit_glsl(fitted, provenance, target, version_line=not args.bare)
    _emit(text, args.out)
    return EXIT_OK


def _cmd_gate(args: argparse.Namespace) -> int:
    from shadefit import glrun, reports

    spec = reports.load_budgets(args.budget)
    try:
        result = reports.run_gate(
            spec, args.command_line, __version__, _settings(args), progress=args.say
        )
    except glrun.GLUnavailableError as error:
        raise UsageError(f"cannot run the GPU checks: {error}") from None
    _emit_all(
        [
            (path, content)
            for path, content in ((args.junit, result.as_junit()), (args.out, result.as_json()))
            if path
        ]
    )
    print(result.table(), end="")
    return EXIT_OK if result.passed else EXIT_BREACH


def _cmd_tradeoff(args: argparse.Namespace) -> int:
    from pathlib import Path

    from shadefit import fits, fresnel, glrun, reports

    metals = _split(args.metals, "--metals")
    models = _split(args.model, "--model") if args.model else None
    for name in models or ():
        fits.model(name)
    for spec in metals:
        fresnel.load_metal(spec)
    if not 1 <= args.repeats <= MAX_REPEATS:
        raise UsageError(f"`--repeats` must lie in [1, {MAX_REPEATS}], got {args.repeats}")
    try:
        result = reports.measure_tradeoff(
            metals, models, _settings(args), args.repeats, progress=args.say
        )
    except glrun.GLUnavailableError as error:
        raise UsageError(f"cannot time the shaders: {error}") from None
    folder = Path(args.out)
    _emit_all(
        [
            (str(folder / "tradeoff.csv"), result.as_csv()),
            (str(folder / "tradeoff.json"), result.as_json()),
            (str(folder / "tradeoff.png"), result.plot_png()),
        ]
    )
    print(result.as_csv(), end="")
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from shadefit import glrun, reports
    from shadefit.data.memo import max_bytes

    scene = reports.load_scene(args.scene)
    folder = Path(args.out) if args.out else Path("out") / scene.name
    workers = reports.figure_workers()  # the environment's settings, before any work
    max_bytes()
    if args.no_cache:  # for this process and the figure workers it starts
        import os

        os.environ["SHADEFIT_CACHE"] = "off"
    try:
        result = reports.run_scene(
            scene,
            folder,
            args.command_line,
            __version__,
            args.say,
            workers=workers,
            replace=args.replace,
            studies=not args.no_studies,
        )
    except glrun.GLUnavailableError as error:
        raise UsageError(f"cannot run the GPU checks: {error}") from None
    if args.junit:
        _emit_all([(args.junit, result.as_junit(__version__))])
    print((folder / "summary.md").read_text(encoding="utf-8"), end="")
    return EXIT_OK if result.passed else EXIT_BREACH


def _cmd_render(args: argparse.Namespace) -> int:
    from pathlib import Path

    from shadefit import glrun, reports

    scene = reports.load_scene(args.scene)
    folder = Path(args.out) if args.out else reports.default_render_folder(scene, args.view)
    try:
        result = reports.render_view(
            scene, args.view, folder, args.command_line, __version__, args.say, replace=args.replace
        )
    except glrun.GLUnavailableError as error:
        raise UsageError(f"cannot render on the GPU: {error}") from None
    s = result.summary
    print(
        f"{result.view} ({s['size']}): {s['compared']} of {s['pixels']} pixels compared, "
        f"{s['edge']} on edges, {s['mismatch'] + s['boundary']} mismatched; largest errors: "
        f"distance {s['distance_error']:.2g}, radiance {s['radiance_error']:.2g}, "
        f"normal {s['normal_error']:.2g}; {'passed' if result.passed else 'FAILED'}; "
        f"written to {result.folder}"
    )
    return EXIT_OK if result.passed else EXIT_BREACH


def _size(count: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if count < 1024 or unit == "GiB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024
    raise AssertionError  # pragma: no cover


def _cmd_cache(args: argparse.Namespace) -> int:
    from shadefit.data.cache import cache_directory, cache_usage, clear_cache
    from shadefit.data.memo import max_bytes

    folder = cache_directory()
    if args.clear:
        files, freed = clear_cache()
        print(f"removed {files} files ({_size(freed)}) from {folder}")
        return EXIT_OK
    usage = cache_usage()
    if args.format == "json":
        document = {
            "folder": str(folder),
            "memo_bound_bytes": max_bytes(),
            "areas": [
                {"name": a.name, "holds": a.what, "files": a.files, "bytes": a.bytes} for a in usage
            ],
        }
        print(json.dumps(document, indent=1))
        return EXIT_OK
    print(f"cache folder: {folder} (SHADEFIT_CACHE_DIR sets another)")
    print(f"bound of memo/: {_size(max_bytes())} (SHADEFIT_CACHE_MAX_MB sets another)")
    width = max(len(a.name) for a in usage)
    for a in usage:
        print(f"  {a.name:<{width}}  {a.files:7d} files  {_size(a.bytes):>10}  {a.what}")
    total = sum(a.bytes for a in usage)
    print(f"  {'total':<{width}}  {sum(a.files for a in usage):7d} files  {_size(total):>10}")
    return EXIT_OK


def _replace_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--replace",
        action="store_true",
        help="replace an existing output file even if shadefit did not write it",
    )


def _quiet_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--quiet",
        action="store_true",
        help="no progress on the terminal (there is none when stderr is not a terminal)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="shadefit",
        description="Fit and validate real-time Fresnel and reflection approximations "
        "against exact references.",
    )
    parser.add_argument("--version", action="version", version=f"shadefit {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    metals = commands.add_parser(
        "metals",
        help="table of the registered metals and their F0",
        description="Every registered metal: key, default dataset, "
        "wavelength range, F0 in RGB, out-of-gamut flag, citation.",
    )
    metals.add_argument(
        "--all-datasets",
        action="store_true",
        help="also list every dataset of each metal and the spread of F0 across them",
    )
    metals.add_argument("--format", choices=("table", "json"), default="table")
    metals.add_argument("--out", help="write to FILE (atomically) instead of stdout")
    _colour_options(metals)
    _quiet_option(metals)
    _replace_option(metals)
    metals.set_defaults(run=_cmd_metals)

    curve = commands.add_parser(
        "curve",
        help="exact reflectance of a metal over angle",
        description="Exact spectral Fresnel reflectance over the incidence "
        "angle, projected to RGB (or per wavelength with --spectral).",
    )
    curve.add_argument(
        "metal",
        metavar="METAL",
        help="registry key (Au), key@dataset (Au@Johnson), or a .yml/.csv file",
    )
    curve.add_argument(
        "--angles", type=int, default=91, help="angles from 0 to 90 degrees (default: 91)"
    )
    curve.add_argument("--spectral", action="store_true", help="per wavelength instead of RGB")
    curve.add_argument("--format", choices=("csv", "json", "png"), default="csv")
    curve.add_argument("--out", help="write to FILE (atomically) instead of stdout")
    _colour_options(curve)
    _replace_option(curve)
    curve.set_defaults(run=_cmd_curve)

    glsl = commands.add_parser(
        "glsl",
        help="fit Fresnel models for metals and write GLSL (or JSON, MaterialX)",
        description="Fit the chosen Fresnel models to each metal's spectral reflectance "
        "(per RGB channel) and write one GLSL file holding only those models and metals: "
        "provenance header, generic sf_* functions, SF_<METAL>_* constants and "
        "fresnel_<metal>(float cos_theta). Nothing is written when a name is unknown.",
    )
    glsl.add_argument(
        "--metals",
        required=True,
        metavar="LIST",
        help="comma-separated registry keys (Au), key@dataset (Au@Johnson) or .yml/.csv files",
    )
    glsl.add_argument(
        "--model",
        default="lazanyi",
        metavar="LIST",
        help=f"comma-separated models: {', '.join(MODEL_NAMES)}; fresnel_<metal> is the "
        "first (default: lazanyi)",
    )
    _choice_option(glsl, "--method", FIT_METHODS, "fit method")
    _choice_option(glsl, "--weighting", WEIGHTINGS, "sample weighting of the fit")
    glsl.add_argument(
        "--samples",
        type=int,
        default=FIT_SAMPLES,
        help=f"fit samples over [0, 1], at most {MAX_FIT_SAMPLES} (default: {FIT_SAMPLES})",
    )
    _choice_option(glsl, "--glsl", GLSL_VERSIONS, "GLSL target (the old spelling of --target)")
    glsl.add_argument(
        "--target",
        choices=SHADER_TARGETS,
        default=None,
        help="shader language and version: glsl330, glsl300es, glsl450, hlsl, msl (Metal) or "
        "wgsl (default: glsl and --glsl's version); every target computes the GLSL's numbers",
    )
    glsl.add_argument(
        "--format",
        choices=("glsl", "json", "materialx"),
        default="glsl",
        help="GLSL source, every number as JSON, or MaterialX OpenPBR parameters",
    )
    _choice_option(
        glsl,
        "--out-of-gamut",
        OUT_OF_GAMUT_POLICIES,
        "OpenPBR colours outside [0, 1] (materialx, json): clip each channel, or divide F0 "
        "and F82 by the largest F0 channel first (keeps the hue)",
    )
    glsl.add_argument(
        "--bare",
        action="store_true",
        help="leave out #version and the ES precision lines (to paste into a shader)",
    )
    glsl.add_argument("--out", help="write to FILE (atomically) instead of stdout")
    _colour_options(glsl)
    _quiet_option(glsl)
    _replace_option(glsl)
    glsl.set_defaults(run=_cmd_glsl)

    gate = commands.add_parser(
        "gate",
        help="run the emitted shaders on the GPU against their budgets (CI)",
        description="Fit, emit and run on the GPU the metals and models of a budget file; "
        "check GPU/JAX parity, that the fit's reported error reproduces, and the max abs "
        "RGB and CIEDE2000 budgets. Exit 0 when all pass, 1 on a breach, 2 when it cannot "
        "run (no GL, bad budget file).",
    )
    gate.add_argument(
        "--budget", metavar="FILE", help="budget TOML (default: the shipped data/budgets.toml)"
    )
    gate.add_argument("--junit", metavar="FILE", help="also write JUnit XML for CI systems")
    gate.add_argument("--out", metavar="FILE", help="also write the results as JSON")
    _colour_options(gate)
    _quiet_option(gate)
    _replace_option(gate)
    gate.set_defaults(run=_cmd_gate)

    tradeoff = commands.add_parser(
        "tradeoff",
        help="error against cost for every Fresnel model (CSV, JSON, Pareto PNG)",
        description="Fit every model to the chosen metals and measure its cost: GPU time "
        "per evaluation (median of repeats, ratio to Schlick in the same run), SPIR-V "
        "instruction counts after spirv-opt -O, and JAX throughput on the CPU. Writes "
        "tradeoff.csv, tradeoff.json and tradeoff.png (Pareto chart naming the device).",
    )
    tradeoff.add_argument(
        "--metals",
        default="Au,Ag,Cu,Al,Fe,Cr",
        metavar="LIST",
        help="comma-separated metals (default: Au,Ag,Cu,Al,Fe,Cr)",
    )
    tradeoff.add_argument("--model", metavar="LIST", help="comma-separated models (default: all)")
    tradeoff.add_argument("--repeats", type=int, default=7, help="timing repeats (default: 7)")
    tradeoff.add_argument(
        "--out", default="out/tradeoff", metavar="DIR", help="output folder (default: out/tradeoff)"
    )
    _colour_options(tradeoff)
    _quiet_option(tradeoff)
    _replace_option(tradeoff)
    tradeoff.set_defaults(run=_cmd_tradeoff)

    run = commands.add_parser(
        "run",
        help="the main job: a scene's cheapest shaders that meet its budgets",
        description="Every effect the scene lists measures its candidates against its exact "
        "reference and emits the cheapest that meets its budget: fresnel (thesis I) "
        "fits every model to each material's spectral reflectance (a metal's, or a "
        "glass's from air) and ranks them by weighted SPIR-V cost; reflect (II) "
        "measures each reflector's distance-impostor lookups against the traced mirror "
        "reflection, ranked by cube-map reads; refract measures each glass's exit "
        "search on its own distance map and lookup on the room's against the exact "
        "trace through the glass, weighed by its material's emitted Fresnel or Schlick "
        "from n, ranked by cube-map reads; clustering (III) measures each receiver's "
        "clustered-map sums against the per-texel reference, ranked by cluster reads; "
        "vpl (IV) renders each VPL count, threshold and mode against full visibility "
        "and a path-traced reference, ranked by shadow rays and pair evaluations. A "
        "scene with a room also has its views traced and checked against the GPU's "
        "renders. One shader file holds what was chosen (fresnel.glsl, and "
        ".hlsl/.metal/.wgsl for the further targets); every emitted function is run on "
        "the GPU and gated. Writes the shaders, results.json, summary.md, report.html "
        "(self-contained), figures/*.png and the effects' samples (*.npz) to the "
        "output folder (replaced only when complete). Results are kept in the cache "
        "folder under what they depend on (`shadefit cache`), so an unchanged scene "
        "re-runs in seconds. Exit 1 when a budget is not met or a GPU check fails (the "
        "outputs are still written), 2 when the scene is invalid (refused before any "
        "work) or the run cannot happen.",
    )
    run.add_argument(
        "scene",
        nargs="?",
        metavar="SCENE",
        help="scene TOML (default: the shipped data/scene.toml)",
    )
    run.add_argument("--out", metavar="DIR", help="output folder (default: out/<scene name>)")
    run.add_argument(
        "--junit",
        metavar="FILE",
        help="also write every GPU check row of every effect (and every unmet budget) as "
        "JUnit XML for CI systems",
    )
    run.add_argument(
        "--no-cache",
        action="store_true",
        help="compute everything again, reading and writing nothing of the cache's run "
        "results (fits, traces, references, studies, GPU passes, figures)",
    )
    run.add_argument(
        "--no-studies",
        action="store_true",
        help="measure only what the choices and the GPU checks need, for a CI gate: leave "
        "out reflect's resolution, reflector-size and offset studies, clustering's lobe, "
        "visibility, offset and prototype-box studies and vpl's serial and parallel timings "
        "(the report and results.json's studies_left_out say so)",
    )
    run.add_argument(
        "--replace",
        action="store_true",
        help="replace the output folder even if it holds files shadefit did not write "
        "(by default only a new or empty folder, or an earlier run's, is written)",
    )
    _quiet_option(run)
    run.set_defaults(run=_cmd_run)

    render = commands.add_parser(
        "render",
        help="one view of a scene traced exactly and rendered on the GPU, as EXR and PNG",
        description="Trace one view of the scene's geometry exactly (float64) and rasterise "
        "it on the GPU (float32): the camera, or the cube map from a reference point "
        "(metals left out). Writes reference.exr, gpu.exr, difference.exr (float32; "
        "channels R, G, B, Z = distance, id = shape id + 1), their PNGs, comparison.png "
        "and render.json into the output folder (replaced only when complete). Exit 1 "
        "when the GPU disagrees with the tracer beyond the tolerances (docs/scenes.md).",
    )
    render.add_argument(
        "scene",
        nargs="?",
        metavar="SCENE",
        help="scene TOML (default: the shipped data/scene.toml)",
    )
    render.add_argument(
        "--view",
        default="camera",
        metavar="VIEW",
        help="camera (default) or cube:POINT, a reference point of the scene's [points]",
    )
    render.add_argument(
        "--out", metavar="DIR", help="output folder (default: out/<scene name>-render-<view>)"
    )
    render.add_argument(
        "--replace",
        action="store_true",
        help="replace the output folder even if it holds files shadefit did not write",
    )
    _quiet_option(render)
    render.set_defaults(run=_cmd_render)

    cache = commands.add_parser(
        "cache",
        help="what the cache folder holds, or clear it",
        description="The cache folder keeps what shadefit can compute again: extracted "
        "datasets, SPIR-V costs, XLA executables and the results of runs (fits, traces, "
        "references, studies, GPU passes, figures), each under a key of exactly what it "
        "depends on, so an unchanged scene re-runs in seconds. Deleting it costs time, "
        "never a result.",
    )
    action = cache.add_mutually_exclusive_group()
    action.add_argument(
        "--info", action="store_true", help="list each area's files and size (the default)"
    )
    action.add_argument(
        "--clear",
        action="store_true",
        help="remove what shadefit keeps there (nothing else in the folder)",
    )
    cache.add_argument("--format", choices=("table", "json"), default="table", help="--info's form")
    cache.set_defaults(run=_cmd_cache)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from ._allocator import tune_allocator

    tune_allocator()  # before any thread allocates (shadefit/_allocator.py)
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.command_line = shlex.join(["shadefit", *argv])
    from shadefit.data.cache import XLA_MAX_BYTES, cache_directory, trim_folder
    from shadefit.fresnel import UserError, enable_compilation_cache
    from shadefit.glrun import GLUnavailableError, ToolMissingError

    xla = Path(enable_compilation_cache())
    if xla == cache_directory("xla") and xla.is_dir() and not xla.is_symlink():
        trim_folder(xla, XLA_MAX_BYTES)  # the command's own folder only
    _PENDING.clear()
    previous = signal.signal(signal.SIGTERM, _terminated)
    try:
        _check_outputs(args)
        from ._progress import fractions, progress

        with (
            progress(args.command, getattr(args, "quiet", False)) as say,
            fractions(lambda share: _raise_pending()),
        ):

            def checked_say(message: str) -> None:
                _raise_pending()
                say(message)

            args.say = checked_say
            return int(args.run(args))
    except KeyboardInterrupt:
        print(
            f"shadefit {args.command}: interrupted; earlier outputs left as they were",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except Terminated:
        print(
            f"shadefit {args.command}: terminated; earlier outputs left as they were",
            file=sys.stderr,
        )
        return EXIT_TERMINATED
    except (UserError, UsageError, GLUnavailableError, ToolMissingError) as error:
        # Checked input (DataError, RangeError, UnknownNameError, bad options) and what
        # the machine lacks: the user's to fix, so a message and no traceback.
        print(f"shadefit {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # writing an output: the path is the user's
        print(f"shadefit {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception:
        traceback.print_exc()
        print(
            f"shadefit {args.command}: internal error (a bug in shadefit {__version__}; "
            "please report it with the traceback above)",
            file=sys.stderr,
        )
        return EXIT_CRASH
    finally:
        signal.signal(signal.SIGTERM, previous)


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that every ``finally`` (staging folders,
    temporary files, worker processes) runs before the exit."""


#: SIGTERMs received. The handler runs in whatever frame Python is in; inside a
#: garbage-collection callback or a ``__del__`` an exception is printed and dropped, so
#: there it only records the signal, and the next progress step (the run reports one
#: before each phase and before committing its outputs) or fraction (the tracer reports
#: one after each batch: shadefit._progress.fraction) raises.
_PENDING: list[int] = []


def _terminated(signum: int, frame: Any) -> None:
    _PENDING.append(signum)
    if not _in_finaliser(frame):
        raise Terminated(signum)


def _in_finaliser(frame: Any) -> bool:
    """Whether ``frame`` runs inside a gc callback or a ``__del__`` (where an exception
    would be dropped)."""
    import gc

    callbacks = {getattr(c, "__code__", None) for c in gc.callbacks}
    while frame is not None:
        if frame.f_code in callbacks or frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _raise_pending() -> None:
    if _PENDING:
        raise Terminated(_PENDING[0])


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output path of the command, checked before any work (shadefit/_outputs.py;
    run's folder is checked by reports.run_scene, before its work)."""
    from ._outputs import Output, OutputError, written_by_shadefit

    if args.command == "run":  # its folder is checked by reports.run_scene
        if args.junit:
            Output.check(args.junit, "--junit", replace=args.replace)
        return
    if args.command == "render":
        return
    if args.command == "tradeoff":
        folder = Path(args.out)
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"--out {args.out}: exists and is not a folder")
        # tradeoff.csv carries no mark of its own: an earlier tradeoff's JSON beside it
        # vouches for the set.
        earlier = folder / "tradeoff.json"
        ours = args.replace or (earlier.is_file() and written_by_shadefit(earlier))
        for name in ("tradeoff.csv", "tradeoff.json", "tradeoff.png"):
            Output.check(str(folder / name), replace=ours)
        return
    for option in ("out", "junit"):
        path = getattr(args, option, None)
        if path:
            Output.check(path, f"--{option}", replace=args.replace)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
