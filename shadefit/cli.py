"""The ``shadefit`` command line.

Imports are lazy: ``shadefit --help`` answers without loading JAX, colour-science or the
refractiveindex.info database. Exit status: 0 on success, 2 for bad input (unknown
metal, bad file, bad option), with the reason on stderr.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from . import __version__

if TYPE_CHECKING:
    import fresnel

EXIT_OK = 0
EXIT_BAD_INPUT = 2

SPACES = ("srgb", "acescg", "display-p3")


def _colour_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("colour")
    group.add_argument(
        "--space", choices=SPACES, default="srgb", help="linear RGB working space (default: srgb)"
    )
    group.add_argument("--illuminant", default="D65", help="CIE illuminant (default: D65)")
    group.add_argument(
        "--observer",
        choices=("cie1931-2", "cie1964-10"),
        default="cie1931-2",
        help="colour-matching functions (default: cie1931-2)",
    )


def _settings(args: argparse.Namespace) -> fresnel.ColourSettings:
    import fresnel

    return fresnel.ColourSettings(
        space=args.space, illuminant=args.illuminant, observer=args.observer
    )


def _emit(text: str | bytes, out: str | None) -> None:
    if out is None or out == "-":
        if isinstance(text, bytes):
            sys.stdout.buffer.write(text)
        else:
            sys.stdout.write(text)
        return
    from fresnel import write_atomically

    write_atomically(out, text)
    print(f"wrote {out}", file=sys.stderr)


def _format_rgb(rgb: Sequence[float]) -> str:
    return " ".join(f"{v:6.4f}" for v in rgb)


def _metals_rows(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np

    import fresnel

    settings = _settings(args)
    grid = settings.grid
    metals = []
    for key, entry in fresnel.registry().items():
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
    return {"colour": settings.describe(), "metals": metals, "shadefit_version": __version__}


def _cmd_metals(args: argparse.Namespace) -> int:
    table = _metals_rows(args)
    if args.format == "json":
        _emit(json.dumps(table, indent=2) + "\n", args.out)
        return EXIT_OK
    out = io.StringIO()
    colour = table["colour"]
    print(
        f"F0 = reflectance at normal incidence in {colour['space_name']}, {colour['illuminant']}, "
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


def _load_material(spec: str) -> fresnel.OpticalConstants:
    import fresnel

    if spec.lower().endswith((".yml", ".yaml", ".csv")):
        return fresnel.load_optical_constants(spec)
    return fresnel.load_metal(spec).constants


def _cmd_curve(args: argparse.Namespace) -> int:
    import numpy as np

    import fresnel

    if args.angles < 2:
        raise ValueError(f"`--angles` must be at least 2, got {args.angles}")
    settings = _settings(args)
    constants = _load_material(args.metal)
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
            raise ValueError("`--format png` needs `--out FILE.png`")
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
    curve.set_defaults(run=_cmd_curve)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except (ValueError, KeyError, OSError) as error:
        # DataError, RangeError (ValueError) and UnknownNameError (KeyError) land here.
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        print(f"shadefit {args.command}: error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
