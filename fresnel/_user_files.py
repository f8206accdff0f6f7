"""Reading a user's own optical constants: refractiveindex.info YAML and CSV.

Both are parsed as text (YAML through the safe loader, CSV by hand); nothing a user
supplies is unpickled or evaluated. Every problem is a :class:`~fresnel.DataError` that
names the file, the line or field, and what was expected.

YAML: the refractiveindex.info page format: ``REFERENCES``, ``COMMENTS`` and a ``DATA``
list whose blocks are ``tabulated nk`` / ``tabulated n`` / ``tabulated k`` (rows of
wavelength in µm and values) or ``formula 1`` … ``formula 9`` (``wavelength_range`` in
µm and ``coefficients``). The index is ``n + i k`` with ``k >= 0``, as on
refractiveindex.info.

CSV: a header naming the columns ``wavelength``, ``n``, ``k`` (any order, comma
separated) where the wavelength column states its unit: ``wavelength_nm``,
``wavelength (um)``, ``wavelength [µm]``, … Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import yaml

from ._errors import DataError
from ._optical_constants import Component, DispersionFormula, OpticalConstants, Tabulated
from ._refractiveindex_formulas import FORMULAS

__all__ = ["load_optical_constants", "parse_csv", "parse_refractiveindex_yaml", "strip_html"]

#: Largest optical-constants file read (bytes): no measured table comes near it.
MAX_FILE_BYTES = 16 * 2**20
#: Wavelength units accepted in a CSV header, as nanometres per unit.
WAVELENGTH_UNITS: dict[str, float] = {
    "nm": 1.0,
    "um": 1e3,
    "µm": 1e3,
    "μm": 1e3,
    "micron": 1e3,
    "microns": 1e3,
    "micrometre": 1e3,
    "micrometer": 1e3,
    "angstrom": 0.1,
    "a": 0.1,
    "å": 0.1,
}

_UNIT_IN_HEADER = re.compile(r"^wavelength\s*(?:[_\s]\s*|\(\s*|\[\s*)([^\s()\[\]]+)\s*[)\]]?$")


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataError(f"{where}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise DataError(f"{where}: expected a finite number, got {text!r}")
    return value


def _check_rows(
    path: str, wavelengths: list[float], lines: list[int], columns: dict[str, list[float]]
) -> None:
    if len(wavelengths) < 2:
        raise DataError(f"{path}: expected at least two rows of data, got {len(wavelengths)}")
    for i in range(1, len(wavelengths)):
        if not wavelengths[i] > wavelengths[i - 1]:
            raise DataError(
                f"{path}, line {lines[i]}: wavelengths must be strictly increasing; "
                f"{wavelengths[i]:g} follows {wavelengths[i - 1]:g}"
            )
    if wavelengths[0] <= 0:
        raise DataError(f"{path}, line {lines[0]}: wavelength must be > 0, got {wavelengths[0]:g}")
    for name, values in columns.items():
        for line, value in zip(lines, values, strict=True):
            if value < 0:
                hint = " (shadefit uses n + ik with k >= 0)" if name == "k" else ""
                raise DataError(f"{path}, line {line}: `{name}` must be >= 0, got {value:g}{hint}")


def parse_csv(text: str, path: str = "<csv>", name: str | None = None) -> OpticalConstants:
    """Optical constants from CSV text with a ``wavelength_<unit>, n, k`` header."""
    header: list[str] | None = None
    header_line = 0
    rows: list[tuple[int, list[str]]] = []
    text = text.removeprefix("\ufeff")  # a byte-order mark, as spreadsheets write
    separator = ","
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if header is None and "," not in line and ";" in line:
            separator = ";"  # as spreadsheets in locales with a decimal comma write
        cells = [c.strip() for c in line.split(separator)]
        if header is None:
            header, header_line = [c.lower() for c in cells], number
        else:
            rows.append((number, cells))
    if header is None:
        raise DataError(f"{path}: empty file; expected a header `wavelength_nm,n,k` and rows")

    scale = None
    columns: dict[str, int] = {}
    for index, cell in enumerate(header):
        if cell.startswith("wavelength"):
            match = _UNIT_IN_HEADER.match(cell)
            unit = match.group(1).lower() if match else None
            if unit is None:
                raise DataError(
                    f"{path}, line {header_line}: the wavelength column {cell!r} must state "
                    f"its unit, e.g. `wavelength_nm` or `wavelength (um)`"
                )
            if unit not in WAVELENGTH_UNITS:
                raise DataError(
                    f"{path}, line {header_line}: unknown wavelength unit {unit!r} in "
                    f"{cell!r}; expected one of {', '.join(WAVELENGTH_UNITS)}"
                )
            scale = WAVELENGTH_UNITS[unit]
            columns["wavelength"] = index
        elif cell in ("n", "k"):
            columns[cell] = index
    missing = [c for c in ("wavelength", "n", "k") if c not in columns]
    if missing:
        raise DataError(
            f"{path}, line {header_line}: missing column(s) {', '.join(missing)}; "
            f"expected a header such as `wavelength_nm,n,k`, got {','.join(header)!r}"
        )
    assert scale is not None

    wl: list[float] = []
    ns: list[float] = []
    ks: list[float] = []
    lines: list[int] = []
    width = len(header)
    for number, cells in rows:
        if len(cells) != width:
            raise DataError(f"{path}, line {number}: expected {width} fields, got {len(cells)}")
        where = f"{path}, line {number}"
        wl.append(_number(cells[columns["wavelength"]], f"{where}, column wavelength") * scale)
        ns.append(_number(cells[columns["n"]], f"{where}, column n"))
        ks.append(_number(cells[columns["k"]], f"{where}, column k"))
        lines.append(number)
    _check_rows(path, wl, lines, {"n": ns, "k": ks})
    grid = np.asarray(wl)
    return OpticalConstants(
        name=name or Path(path).stem,
        n=Tabulated(grid, np.asarray(ns)),
        k=Tabulated(grid, np.asarray(ks)),
        citation="",
        source=path,
    )


def _scalar(node: yaml.Node, path: str, field: str) -> str:
    if not isinstance(node, yaml.ScalarNode):
        raise DataError(f"{path}, line {node.start_mark.line + 1}: `{field}` must be text")
    return str(node.value)


def _tabulated_block(
    node: yaml.ScalarNode, path: str, field: str, names: tuple[str, ...]
) -> list[Tabulated]:
    # A block scalar (`data: |`) starts on the line after its key.
    first = node.start_mark.line + (2 if node.style in ("|", ">") else 1)
    wl: list[float] = []
    values: list[list[float]] = [[] for _ in names]
    lines: list[int] = []
    for offset, raw in enumerate(str(node.value).splitlines()):
        cells = raw.split()
        if not cells:
            continue
        number = first + offset
        if len(cells) != 1 + len(names):
            raise DataError(
                f"{path}, line {number}: `{field}` rows need {1 + len(names)} numbers "
                f"(wavelength in µm, {', '.join(names)}), got {len(cells)}"
            )
        where = f"{path}, line {number}, `{field}`"
        wl.append(_number(cells[0], where) * 1e3)
        for column, cell in zip(values, cells[1:], strict=True):
            column.append(_number(cell, where))
        lines.append(number)
    _check_rows(path, wl, lines, dict(zip(names, values, strict=True)))
    grid = np.asarray(wl)
    return [Tabulated(grid, np.asarray(v)) for v in values]


_PLAIN_TAGS = frozenset(
    f"tag:yaml.org,2002:{name}" for name in ("str", "int", "float", "bool", "null", "map", "seq")
)


def _check_tags(node: yaml.Node | None, path: str) -> None:
    """Reject any explicit tag beyond plain YAML types (``!!python/...`` and the like)."""
    stack = [node] if node is not None else []
    while stack:
        current = stack.pop()
        if current.tag not in _PLAIN_TAGS:
            raise DataError(
                f"{path}, line {current.start_mark.line + 1}: unsupported YAML tag "
                f"{current.tag!r}; only plain text, numbers, lists and mappings are read"
            )
        if isinstance(current, yaml.MappingNode):
            stack.extend(item for pair in current.value for item in pair)
        elif isinstance(current, yaml.SequenceNode):
            stack.extend(current.value)


class _NoAliases(yaml.SafeLoader):
    """The safe loader, refusing aliases (``*name``): data pages need none, and alias
    graphs are how a small file becomes a cycle or an exponential blow-up (billion
    laughs). Without them composing is linear in the file's size."""

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node | None:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _AliasFound(event.start_mark.line + 1, str(event.anchor))
        return super().compose_node(parent, index)


class _AliasFound(Exception):
    def __init__(self, line: int, anchor: str) -> None:
        super().__init__(line, anchor)
        self.line = line
        self.anchor = anchor


def parse_refractiveindex_yaml(
    text: str, path: str = "<yaml>", name: str | None = None
) -> OpticalConstants:
    """Optical constants from a refractiveindex.info YAML page (safe loader, no aliases)."""
    try:
        root = yaml.compose(text, Loader=_NoAliases)
    except _AliasFound as alias:
        raise DataError(
            f"{path}, line {alias.line}: YAML alias *{alias.anchor}: aliases are not "
            "accepted in data files (write the values out)"
        ) from None
    except yaml.YAMLError as error:
        raise DataError(f"{path}: not valid YAML: {error}") from None
    _check_tags(root, path)
    if not isinstance(root, yaml.MappingNode):
        raise DataError(f"{path}: expected a mapping with a `DATA` list at the top level")
    top = {_scalar(k, path, "key"): v for k, v in root.value}
    if "DATA" not in top:
        raise DataError(f"{path}: missing field `DATA` (a list of data blocks)")
    blocks = top["DATA"]
    if not isinstance(blocks, yaml.SequenceNode) or not blocks.value:
        raise DataError(
            f"{path}, line {blocks.start_mark.line + 1}: `DATA` must be a non-empty list"
        )

    n: Component | None = None
    k: Component | None = None
    for index, block in enumerate(blocks.value):
        label = f"DATA[{index}]"
        line = block.start_mark.line + 1
        if not isinstance(block, yaml.MappingNode):
            raise DataError(f"{path}, line {line}: `{label}` must be a mapping with a `type`")
        fields = {_scalar(key, path, label): value for key, value in block.value}
        if "type" not in fields:
            raise DataError(f"{path}, line {line}: `{label}` has no `type`")
        kind = _scalar(fields["type"], path, f"{label}.type").strip()
        if kind.startswith("tabulated"):
            if "data" not in fields:
                raise DataError(f"{path}, line {line}: `{label}` ({kind}) has no `data`")
            data = fields["data"]
            if not isinstance(data, yaml.ScalarNode):
                raise DataError(
                    f"{path}, line {data.start_mark.line + 1}: `{label}.data` must be text"
                )
            names = {"tabulated nk": ("n", "k"), "tabulated n": ("n",), "tabulated k": ("k",)}
            if kind not in names:
                raise DataError(
                    f"{path}, line {line}: `{label}.type` {kind!r} is not one of "
                    "'tabulated nk', 'tabulated n', 'tabulated k', 'formula 1'…'formula 9'"
                )
            parts = dict(
                zip(
                    names[kind],
                    _tabulated_block(data, path, f"{label}.data", names[kind]),
                    strict=True,
                )
            )
            for part in parts:
                if (n if part == "n" else k) is not None:
                    raise DataError(
                        f"{path}, line {line}: `{label}` ({kind}) gives {part} again; "
                        f"an earlier block of `DATA` already did (one block per quantity)"
                    )
            n = parts.get("n", n)
            k = parts.get("k", k)
        elif kind.startswith("formula"):
            number_text = kind.removeprefix("formula").strip()
            if not number_text.isdigit() or int(number_text) not in FORMULAS:
                raise DataError(
                    f"{path}, line {line}: `{label}.type` {kind!r}: "
                    "expected 'formula 1' … 'formula 9'"
                )
            for needed in ("coefficients", "wavelength_range"):
                if needed not in fields:
                    raise DataError(f"{path}, line {line}: `{label}` ({kind}) has no `{needed}`")
            where = (
                f"{path}, line {fields['coefficients'].start_mark.line + 1}, `{label}.coefficients`"
            )
            coefficients = [
                _number(c, where) for c in _scalar(fields["coefficients"], path, label).split()
            ]
            range_line = fields["wavelength_range"].start_mark.line + 1
            where = f"{path}, line {range_line}, `{label}.wavelength_range`"
            bounds = [
                _number(c, where) * 1e3
                for c in _scalar(fields["wavelength_range"], path, label).split()
            ]
            if not coefficients:
                raise DataError(
                    f"{where.replace('wavelength_range', 'coefficients')}: no coefficients"
                )
            if len(bounds) != 2 or not 0 < bounds[0] < bounds[1]:
                raise DataError(f"{where}: expected two increasing positive wavelengths in µm")
            if n is not None:
                raise DataError(
                    f"{path}, line {line}: `{label}` ({kind}) gives n again; an earlier "
                    "block of `DATA` already did (one block per quantity)"
                )
            n = DispersionFormula(
                int(number_text), np.asarray(coefficients), (bounds[0], bounds[1])
            )
        else:
            raise DataError(
                f"{path}, line {line}: `{label}.type` {kind!r} is not a known data type"
            )
    if n is None:
        raise DataError(f"{path}: `DATA` holds no real index n (only k)")

    def text_field(key: str) -> str:
        node = top.get(key)
        return _scalar(node, path, key).strip() if node is not None else ""

    return OpticalConstants(
        name=name or Path(path).stem,
        n=n,
        k=k,
        citation=strip_html(text_field("REFERENCES")),
        source=path,
        comments=text_field("COMMENTS"),
    )


def strip_html(text: str) -> str:
    """Plain text of a refractiveindex.info reference (they hold <a>, <i>, <b> tags)."""
    return re.sub(r"\s+", " ", re.sub(r"<[^>]*>", "", text)).strip()


def load_optical_constants(path: str | Path) -> OpticalConstants:
    """Load a user's optical-constants file: ``.yml``/``.yaml`` or ``.csv``."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".yml", ".yaml", ".csv"):
        raise DataError(f"{p}: unknown file type {suffix!r}; expected .yml, .yaml or .csv")
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise DataError(
                f"{p}: {size / 2**20:.0f} MiB; optical-constants files are read up to "
                f"{MAX_FILE_BYTES // 2**20} MiB (refractiveindex.info's largest is under 1 MiB)"
            )
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataError(f"{p}: no such file") from None
    except UnicodeDecodeError as error:
        raise DataError(f"{p}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    if suffix == ".csv":
        return parse_csv(text, str(p))
    return parse_refractiveindex_yaml(text, str(p))
