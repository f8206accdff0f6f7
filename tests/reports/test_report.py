"""The report of ``shadefit run`` (issue 5): its files, a self-contained page whose every
figure loads in a real browser (headless Chromium), text from data files escaped, and
its numbers checked against independent closed forms."""

from __future__ import annotations

import base64
import json
import re
import struct
from collections.abc import Iterator
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from shadefit.cli import EXIT_OK, main
from shadefit.fresnel import ColourSettings, Metal, OpticalConstants, load_metal, metal_datasets
from shadefit.reports import _fresnel_effect as fresnel_effect
from tests.conftest import _require_gl

SCENE = """name = "tiny"
glsl = "330"

[fresnel]
models = ["schlick", "f82", "lazanyi", "exact_rgb"]
budget = { max_abs = 0.03, delta_e = 2.0 }

[materials.gold]
metal = "Au"

[materials.iron]
metal = "Fe"
"""
#: A citation as a hostile data file could carry it: it must reach the page as text.
HOSTILE = '<script>window.shadefit_injected = 1;</script><img src=x onerror="x()"> & "q"'
FIGURES_PER_MATERIAL = ("swatch", "curves", "errors", "nk", "f0")
#: |closed form − report| allowed for numbers rounded to 7 significant digits.
SERIES_TOLERANCE = 1e-6
#: Independent NumPy Fresnel against the JAX reference, on the same grid.
INDEPENDENT_TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """One run of the tiny scene; iron's citation is replaced by :data:`HOSTILE`."""
    _require_gl()
    folder = tmp_path_factory.mktemp("report")
    scene = folder / "scene.toml"
    scene.write_text(SCENE, encoding="utf-8")

    def hostile(spec: str) -> Metal:
        metal = load_metal(spec)
        if metal.key != "Fe":
            return metal
        c = metal.constants
        constants = OpticalConstants(c.name, c.n, c.k, HOSTILE, c.source, c.comments)
        return Metal(metal.key, metal.dataset, constants, metal.is_default)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(fresnel_effect, "load_metal", hostile)
        assert main(["run", str(scene), "--out", str(folder / "out"), "--quiet"]) == EXIT_OK
    yield folder / "out"


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height from the PNG's IHDR chunk (PNG spec, section 11.2.2)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return int(width), int(height)


def _expected_figures() -> list[str]:
    names = ["pareto.png", "three_wavelength.png"]
    names += [f"{m}_{kind}.png" for m in ("gold", "iron") for kind in FIGURES_PER_MATERIAL]
    return sorted(f"figures/{name}" for name in names)


@pytest.mark.gl
def test_the_report_files(report: Path) -> None:
    assert sorted(p.name for p in report.iterdir()) == [
        ".shadefit-run.json",
        "figures",
        "fresnel.glsl",
        "report.html",
        "results.json",
        "summary.md",
    ]
    figures = sorted(str(p.relative_to(report)) for p in (report / "figures").iterdir())
    assert figures == _expected_figures()
    assert json.loads((report / "results.json").read_text())["figures"] == figures
    for name in figures:
        data = (report / name).read_bytes()
        width, height = _png_size(data)
        assert width > 300 and height > 150
        assert b"tIME" not in data  # no time stamp: the same numbers give the same bytes
    assert "report.html" in (report / "summary.md").read_text()


@pytest.mark.gl
def test_the_page_is_self_contained_and_escapes_data_text(report: Path) -> None:
    html = (report / "report.html").read_text(encoding="utf-8")
    page = _Page()
    page.feed(html)
    tags = [tag for tag, _ in page.tags]
    assert "script" not in tags and "link" not in tags and "iframe" not in tags
    images = [attrs for tag, attrs in page.tags if tag == "img"]
    assert sorted(str(a["data-file"]) for a in images) == _expected_figures()
    for attrs in images:
        source = str(attrs["src"])
        assert source.startswith("data:image/png;base64,")
        embedded = base64.b64decode(source.split(",", 1)[1], validate=True)
        assert embedded == (report / str(attrs["data-file"])).read_bytes()
        assert attrs["alt"]
    links = [str(a["href"]) for tag, a in page.tags if tag == "a"]
    assert links and all(link.startswith("#") for link in links)
    ids = {a.get("id") for _, a in page.tags}
    assert all(link[1:] in ids for link in links)
    # The hostile citation arrives as text only.
    assert HOSTILE not in html and "shadefit_injected" in html
    assert "&lt;script&gt;window.shadefit_injected = 1;&lt;/script&gt;" in html
    assert "onerror=&#34;x()&#34;" in html  # markupsafe writes " as &#34;


@pytest.mark.gl
def test_the_page_opens_with_the_verdict_and_what_was_chosen(report: Path) -> None:
    """Issue 28's reading order: the verdict, one table of what was chosen (every item,
    with the run's own choice), the contents, then the sections; every in-page link lands
    on an element of the page; summary.md gives each table a heading and blank lines."""
    page = (report / "report.html").read_text(encoding="utf-8")
    document = json.loads((report / "results.json").read_text(encoding="utf-8"))
    verdict, choices, contents = (
        page.index('class="verdict'),
        page.index('<h2 id="choices">'),
        page.index('<nav class="contents">'),
    )
    assert verdict < choices < contents < page.index("<section ")
    first = page[choices:contents]
    for material in document["effects"]["fresnel"]["materials"]:
        row = next(r for r in first.split("<tr>") if f"<td>{material['material']} (" in r)
        assert f"<td>{material['emitted']}</td>" in row
        assert ('<td class="pass">yes</td>' in row) == (material["chosen"] is not None)
    ids = set(re.findall(r'id="([^"]+)"', page))
    targets = re.findall(r'href="#([^"]+)"', page)
    assert targets and set(targets) <= ids
    summary = (report / "summary.md").read_text(encoding="utf-8").splitlines()
    assert "## Fresnel (thesis I)" in summary
    for i, line in enumerate(summary):
        if line.startswith("|") and not summary[i - 1].startswith("|"):  # a table starts
            assert summary[i - 1] == "" and summary[i - 2].startswith("## "), summary[i - 2 : i]


@pytest.mark.gl
def test_every_figure_loads_in_headless_chromium(report: Path, chromium: Any) -> None:
    chromium.get((report / "report.html").resolve().as_uri())
    folds: dict[str, int] = chromium.execute_script(
        "const all = Array.from(document.querySelectorAll('details'));"
        " const closed = all.filter(d => !d.open).length;"
        " all.forEach(d => { d.open = true; });"  # every fold unfolded, as a reader would
        " return {all: all.length, closed: closed};"
    )
    assert folds["all"] == folds["closed"] == 2  # a fold per material, closed on opening
    state: dict[str, Any] = chromium.execute_script(
        "return {title: document.title, ready: document.readyState,"
        " injected: window.shadefit_injected === undefined ? null : 1,"
        " images: Array.from(document.images).map(i => ({file: i.dataset.file,"
        " complete: i.complete, width: i.naturalWidth, height: i.naturalHeight,"
        " shown: i.getBoundingClientRect().width}))};"
    )
    assert state["title"] == "shadefit report: tiny" and state["ready"] == "complete"
    assert state["injected"] is None
    images = state["images"]
    assert sorted(i["file"] for i in images) == _expected_figures()
    for image in images:
        assert image["complete"] and image["shown"] > 0, image
        assert (image["width"], image["height"]) == _png_size((report / image["file"]).read_bytes())


def _conductor(cos: np.ndarray, n: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Unpolarised Fresnel reflectance from the complex amplitudes (Born & Wolf §1.5.2):
    an independent second algorithm to the real-arithmetic form shadefit uses."""
    eta = n + 1j * k
    cos = cos[:, None]
    cos_t = np.sqrt(eta**2 - (1 - cos**2) + 0j) / eta
    rs = (cos - eta * cos_t) / (cos + eta * cos_t)
    rp = (eta * cos - cos_t) / (eta * cos + cos_t)
    return 0.5 * (np.abs(rs) ** 2 + np.abs(rp) ** 2)


@pytest.mark.gl
def test_the_reported_numbers_match_independent_closed_forms(report: Path) -> None:
    document = json.loads((report / "results.json").read_text())
    materials = document["effects"]["fresnel"]["materials"]
    gold = next(m for m in materials if m["material"] == "gold")
    numbers = gold["report"]
    curves = numbers["curves"]
    cos = np.cos(np.radians(np.asarray(curves["angle_deg"])))
    cos[-1] = 0.0
    # Schlick's curve from its closed form and the fitted F0.
    f0 = np.asarray(gold["fits"]["schlick"]["params"]["f0"])
    schlick = f0 + (1 - f0) * (1 - cos[:, None]) ** 5
    assert np.max(np.abs(np.asarray(curves["models"]["schlick"]) - schlick)) < SERIES_TOLERANCE
    # The shortcut: complex-amplitude Fresnel at n, k of 650, 550, 450 nm.
    shortcut = numbers["three_wavelength"]
    n_k = load_metal("Au").constants.evaluate(np.array([650.0, 550.0, 450.0]))
    assert np.allclose(shortcut["n"], n_k[0]) and np.allclose(shortcut["k"], n_k[1])
    independent = _conductor(cos, np.asarray(shortcut["n"]), np.asarray(shortcut["k"]))
    error = np.max(np.abs(np.asarray(curves["three_wavelength"]) - independent))
    assert error < SERIES_TOLERANCE
    # Its error against the spectral truth is the largest per channel; on this coarser
    # grid the difference can only be smaller.
    coarse = np.abs(independent - np.asarray(curves["exact"])).max(axis=0)
    assert np.all(coarse <= np.asarray(shortcut["max_abs"]) + SERIES_TOLERANCE)
    assert np.all(coarse >= 0.9 * np.asarray(shortcut["max_abs"]))
    # The F0 spread: every dataset of gold is listed; the one in use is 0 ΔE from itself.
    datasets = numbers["f0_datasets"]
    assert [d["dataset"] for d in datasets] == list(metal_datasets("Au"))
    used = [d for d in datasets if d["in_use"]]
    assert (
        len(used) == 1 and used[0]["dataset"] == "McPeak" and used[0]["delta_e_2000_to_used"] == 0
    )
    for d in datasets:
        covers = d["range_nm"][0] <= 380 and d["range_nm"][1] >= 780
        assert (d["f0"] is not None) == covers, d
        assert covers or "not 380-780 nm" in d["unusable"]
    # F0 of the dataset in use, by the independent Fresnel and the colour weights.
    weights = np.asarray(fresnel_weights())
    sampled = load_metal("Au").constants.resample(ColourSettings().grid)
    f0_rgb = weights @ _conductor(np.array([1.0]), sampled.n, sampled.k)[0]
    assert np.allclose(used[0]["f0"], f0_rgb, atol=INDEPENDENT_TOLERANCE)
    # n and k as plotted are the dataset's.
    assert np.allclose(numbers["optical_constants"]["n"], sampled.n, rtol=1e-6)
    assert (
        numbers["swatch"]["delta_e_2000_max"]
        <= gold["fits"][gold["emitted"]]["errors"]["delta_e_2000_max"] * 1.01 + 1e-3
    )


def fresnel_weights() -> np.ndarray:
    from shadefit.fresnel import rgb_weights

    return np.asarray(rgb_weights(ColourSettings()))


@pytest.mark.gl
def test_sphere_swatch_geometry_and_colour() -> None:
    from shadefit.fits import FittedMetal, Provenance, emit_glsl, fit_models
    from shadefit.reports._swatches import SWATCH_PIXELS, render_swatch

    settings = ColourSettings()
    metal = load_metal("Cu")
    fits = fit_models(metal, ["schlick"], "lsq", "rgb", settings)
    library = emit_glsl(
        [FittedMetal(metal, tuple(fits))], Provenance("t", settings, "lsq", "cos", 512, "0"), "330"
    )
    swatch = render_swatch(library, "fresnel_cu_schlick", metal, settings)
    size = SWATCH_PIXELS
    assert swatch.model.shape == swatch.exact.shape == (size, size, 3)
    # Pixels touched by the unit disc: π/4 of the square plus the rim's partial pixels.
    fraction = swatch.inside.mean()
    assert np.pi / 4 < fraction < np.pi / 4 + 4 * np.pi / size
    assert not swatch.inside[0, 0] and np.all(swatch.model[~swatch.inside] == 0)
    # At the centre (normal incidence) Schlick is exact: model / exact = F0 / F0 = 1.
    centre = slice(size // 2 - 2, size // 2 + 2)
    ratio = swatch.model[centre, centre] / swatch.exact[centre, centre]
    assert np.allclose(ratio, 1.0, atol=2e-3)
    assert swatch.delta_e_max <= fits[0].errors.delta_e_max * 1.01 + 1e-3
    assert swatch.delta_e_max > 0.5 * fits[0].errors.delta_e_max  # the rim is on the sphere
    with pytest.raises(ValueError, match="GLSL identifier"):
        render_swatch(library, "f(x); discard", metal, settings)
