"""report.html of ``shadefit run``: one self-contained page, every figure embedded as a
base64 PNG, no script, no external resource.

Built with Jinja2 templates (``reports/templates/``) with autoescape on, so every text
that comes from a data file (citations, names, sources) is escaped by default. The page
holds the verdict and provenance, then each effect's section, rendered from that
effect's own template (:class:`~reports._effect.Section`).
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from functools import cache
from typing import Any

import jinja2
import numpy as np
from markupsafe import Markup

from shadefit.fresnel import THREE_WAVELENGTHS_NM

from ._effect import EFFECT_TITLES
from ._results import RunResult

__all__ = ["render_section", "report_html"]

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1180px;
       color: #1d1d1f; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #d0d0d0; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #1b7a1b; font-weight: 600; } .fail { color: #b00020; font-weight: 600; }
.verdict { padding: 0.6em 1em; border-radius: 6px; font-weight: 600; }
.verdict.pass { background: #e3f4e3; } .verdict.fail { background: #fde4e7; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.88em; color: #555; }
code { font-size: 0.92em; } .small { font-size: 0.85em; color: #555; }
nav a { margin-right: 0.8em; }
nav.contents { margin: 1.2em 0; padding: 0.5em 0.8em; background: #f6f6f6; border-radius: 6px; }
details { margin: 0.8em 0; border: 1px solid #e2e2e2; border-radius: 6px; padding: 0 0.8em; }
details > summary { cursor: pointer; padding: 0.4em 0; font-weight: 600; }
details > summary h2, details > summary h3 { display: inline; border: none; margin: 0; }
"""


def _triple(values: Sequence[float] | np.ndarray, digits: int = 4) -> str:
    return ", ".join(f"{float(v):.{digits}g}" for v in values)


def _constants(values: Any) -> str:
    array = np.atleast_1d(np.asarray(values))
    integer = np.issubdtype(array.dtype, np.integer)
    return ", ".join(str(int(v)) if integer else f"{float(v):.9g}" for v in array)


@cache
def _environment() -> jinja2.Environment:
    environment = jinja2.Environment(
        loader=jinja2.PackageLoader("shadefit.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    environment.filters["base64"] = lambda data: base64.b64encode(data).decode("ascii")
    environment.filters["triple"] = _triple
    environment.filters["constants"] = _constants
    environment.globals["three_wavelengths"] = ", ".join(f"{w:g}" for w in THREE_WAVELENGTHS_NM)
    return environment


def render_section(template: str, values: dict[str, Any]) -> Markup:
    """An effect's section: its template rendered with autoescape (safe to embed)."""
    return Markup(_environment().get_template(template).render(**values))


def report_html(result: RunResult, command: str, version: str) -> str:
    """The whole page (see the module docstring): the verdict, the provenance and the
    table of what was chosen first, then the contents, then each effect's section (the
    geometry's checks last)."""
    scene = result.scene
    outcomes = sorted(result.outcomes, key=lambda o: o.measured.effect == "geometry")
    frames = [o for o in outcomes if o.measured.effect == "image"]
    outcomes = [o for o in outcomes if o.measured.effect != "image"]
    return (
        _environment()
        .get_template("report.html.j2")
        .render(
            result=result,
            scene=scene,
            style=Markup(_STYLE),
            colour=", ".join(f"{k} {v}" for k, v in scene.settings.describe().items()),
            command=command,
            version=version,
            choices=[row for o in outcomes for row in o.measured.choice_rows()],
            frame=render_section(frames[0].section.template, frames[0].section.values)
            if frames
            else None,
            sections=[
                {
                    "effect": o.measured.effect,
                    "title": EFFECT_TITLES.get(o.measured.effect, o.measured.effect),
                    "html": render_section(o.section.template, o.section.values),
                }
                for o in outcomes
            ],
        )
    )
