"""The one schema layer of the TOML files users hand shadefit (scenes, gate budgets):
typed access with an unknown-key check, where every error names the file, the line and
the dotted field, and says what was expected.

``tomllib`` parses; it keeps no positions, so :func:`key_lines` scans the (already valid)
text once more for the line where each dotted key is defined: table headers, arrays of
tables, dotted and quoted keys, inline tables and arrays over several lines, and ``#``
or brackets inside strings (a regex over lines gets those wrong).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from shadefit import data
from shadefit.fits import Budget
from shadefit.fresnel import DataError, close_matches

__all__ = ["MAPPING_SOURCE", "Node", "key_lines", "mapping_node", "read_toml"]

#: How errors name a file given as a Python mapping (no lines to cite).
MAPPING_SOURCE = "<scene mapping>"

_BARE = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


class _Scanner:
    """Line of every dotted key of valid TOML text (see the module docstring)."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0
        self.line = 1
        self.where: dict[str, int] = {}
        self.table_counts: dict[str, int] = {}

    # -- characters -------------------------------------------------------------
    def peek(self, offset: int = 0) -> str:
        index = self.pos + offset
        return self.text[index] if index < len(self.text) else ""

    def advance(self, count: int = 1) -> None:
        for _ in range(count):
            if self.peek() == "\n":
                self.line += 1
            self.pos += 1

    def skip_blank(self, newlines: bool) -> None:
        """Spaces, tabs, comments and (with ``newlines``) line breaks."""
        while self.pos < len(self.text):
            ch = self.peek()
            if ch in " \t\r" or (newlines and ch == "\n"):
                self.advance()
            elif ch == "#":
                while self.peek() not in ("\n", ""):
                    self.advance()
            else:
                return

    def string(self) -> str:
        """Read a string of any of TOML's four kinds; returns its (raw) content."""
        quote = self.peek()
        multi = self.text.startswith(quote * 3, self.pos)
        self.advance(3 if multi else 1)
        start = self.pos
        while self.pos < len(self.text):
            if quote == '"' and self.peek() == "\\":
                self.advance(2)
                continue
            if multi and self.text.startswith(quote * 3, self.pos):
                end = self.pos
                self.advance(3)
                while self.peek() == quote:  # up to two quotes may end the content
                    self.advance()
                return self.text[start:end]
            if not multi and self.peek() == quote:
                end = self.pos
                self.advance()
                return self.text[start:end]
            self.advance()
        return self.text[start:]

    # -- keys and values --------------------------------------------------------
    def key(self) -> list[str]:
        parts = []
        while True:
            self.skip_blank(False)
            if self.peek() in "\"'":
                parts.append(self.string())
            else:
                start = self.pos
                while self.peek() and self.peek() in _BARE:
                    self.advance()
                parts.append(self.text[start : self.pos])
            self.skip_blank(False)
            if self.peek() != ".":
                return parts
            self.advance()

    def record(self, path: Sequence[str], line: int) -> None:
        self.where.setdefault(".".join(path), line)

    def value(self, path: list[str]) -> None:
        ch = self.peek()
        if ch in "\"'":
            self.string()
        elif ch == "[":
            self.advance()
            index = 0
            while True:
                self.skip_blank(True)
                if self.peek() == "]":
                    self.advance()
                    return
                self.record([*path, str(index)], self.line)
                self.value([*path, str(index)])
                index += 1
                self.skip_blank(True)
                if self.peek() == ",":
                    self.advance()
        elif ch == "{":
            self.advance()
            while True:
                self.skip_blank(True)
                if self.peek() == "}":
                    self.advance()
                    return
                self.key_value(path)
                self.skip_blank(True)
                if self.peek() == ",":
                    self.advance()
        else:  # number, boolean, date: up to the next delimiter
            while self.peek() and self.peek() not in ",]}\n#":
                self.advance()

    def key_value(self, table: list[str]) -> None:
        line = self.line
        path = [*table, *self.key()]
        for depth in range(len(table) + 1, len(path) + 1):  # dotted keys define tables
            self.record(path[:depth], line)
        self.skip_blank(False)
        self.advance()  # "="
        self.skip_blank(False)
        self.value(path)

    def document(self) -> dict[str, int]:
        table: list[str] = []
        while True:
            self.skip_blank(True)
            if not self.peek():
                return self.where
            if self.peek() == "[":
                line = self.line
                array = self.peek(1) == "["
                self.advance(2 if array else 1)
                table = self.key()
                self.advance(2 if array else 1)
                if array:
                    name = ".".join(table)
                    index = self.table_counts.get(name, 0)
                    self.table_counts[name] = index + 1
                    self.record(table, line)
                    table = [*table, str(index)]
                for depth in range(1, len(table) + 1):
                    self.record(table[:depth], line)
            else:
                self.key_value(table)


def key_lines(text: str) -> dict[str, int]:
    """The line (1-based) where each dotted key of the valid TOML ``text`` is defined;
    array elements are numbered (``materials.0``)."""
    return _Scanner(text).document()


def read_toml(path: str | Path | None, shipped: str) -> Node:
    """The root :class:`Node` of ``path``, or of the shipped ``data/<shipped>`` when
    ``path`` is None; a missing file, bad encoding or bad TOML raises :class:`DataError`
    naming it."""
    if path is None:
        where, text = f"data/{shipped}", data.read_text(shipped)
    else:
        where = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise DataError(f"{where}: no such file") from None
        except IsADirectoryError:
            raise DataError(f"{where}: a folder, not a TOML file") from None
        except UnicodeDecodeError as error:
            raise DataError(f"{where}: not UTF-8 text ({error.reason})") from None
        except OSError as error:
            raise DataError(f"{where}: cannot be read ({error.strerror})") from None
    try:
        value = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DataError(f"{where}: not valid TOML: {error}") from None
    return Node(value, (), where, key_lines(text))


def _plain(value: Any) -> Any:
    """``value`` with tuples as lists, as tomllib gives them (the accessors test for lists)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def mapping_node(value: Mapping[str, Any], source: str = MAPPING_SOURCE) -> Node:
    """The root :class:`Node` of a file's tables given as Python values (what
    :func:`tomllib.loads` returns; tuples are read as lists): errors name ``source`` and
    the dotted field, without a line."""
    return Node(_plain(value), (), source, {})


class Node:
    """A value of a TOML file with its dotted path; typed accessors raise
    :class:`DataError` naming the file, the line and the field."""

    def __init__(self, value: Any, path: tuple[str, ...], source: str, lines: dict[str, int]):
        self.value = value
        self.path = path
        self.source = source
        self._lines = lines

    @property
    def field(self) -> str:
        return ".".join(self.path)

    def line(self) -> int | None:
        """The line of this field, or of its nearest ancestor that has one."""
        for depth in range(len(self.path), 0, -1):
            key = ".".join(self.path[:depth])
            if key in self._lines:
                return self._lines[key]
        return None

    def error(self, message: str) -> DataError:
        line = self.line()
        at = f", line {line}" if line else ""
        field = f" `{self.field}`:" if self.path else ""
        return DataError(f"{self.source}{at}:{field} {message}")

    def child(self, key: str, value: Any) -> Node:
        return Node(value, (*self.path, key), self.source, self._lines)

    # -- tables -------------------------------------------------------------------
    def table(self, allowed: Iterable[str] | None = None) -> Node:
        """This node, checked to be a table whose keys are all ``allowed``."""
        if not isinstance(self.value, dict):
            raise self.error(f"expected a table, got {_kind(self.value)}")
        if allowed is not None:
            allowed = tuple(allowed)
            for key in self.value:
                if key not in allowed:
                    hint = close_matches(key, allowed)
                    raise self.child(key, None).error(
                        "unknown key"
                        + (f"; did you mean {hint[0]!r}?" if hint else "")
                        + f" (allowed: {', '.join(allowed)})"
                    )
        return self

    def has(self, key: str) -> bool:
        return isinstance(self.value, dict) and key in self.value

    def get(self, key: str, default: Any = None) -> Node:
        """The child ``key``; a node holding ``default`` (at that path) when absent."""
        self.table()
        return self.child(key, self.value.get(key, default))

    def require(self, key: str, what: str) -> Node:
        """The child ``key``, which must be present (``what`` says what it is)."""
        self.table()
        if key not in self.value:
            raise self.error(f"missing `{key}` ({what})")
        return self.child(key, self.value[key])

    def items(self) -> Iterator[tuple[str, Node]]:
        self.table()
        for key, value in self.value.items():
            yield key, self.child(key, value)

    # -- scalars -------------------------------------------------------------------
    def text(self, choices: Sequence[str] | None = None) -> str:
        if not isinstance(self.value, str):
            raise self.error(f"expected text, got {_kind(self.value)} {self.value!r}")
        if choices is not None and self.value not in choices:
            hint = close_matches(self.value, choices)
            raise self.error(
                f"expected one of {', '.join(choices)}, got {self.value!r}"
                + (f"; did you mean {hint[0]!r}?" if hint else "")
            )
        return self.value

    def number(self) -> float:
        """A finite positive number."""
        value = self.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a positive number, got {_kind(value)} {value!r}")
        if not (math.isfinite(value) and value > 0):
            raise self.error(f"expected a finite positive number, got {value!r}")
        return float(value)

    def real(self, low: float = -math.inf, high: float = math.inf) -> float:
        """A finite number in ``[low, high]``."""
        value = self.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a number, got {_kind(value)} {value!r}")
        if not math.isfinite(value):
            raise self.error(f"expected a finite number, got {value!r}")
        if not low <= value <= high:
            raise self.error(f"expected a number in [{low:g}, {high:g}], got {value!r}")
        return float(value)

    def integer(self, low: int, high: int) -> int:
        """A whole number in ``[low, high]``."""
        value = self.value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"expected a whole number, got {_kind(value)} {value!r}")
        if not low <= value <= high:
            raise self.error(f"expected a whole number in [{low}, {high}], got {value!r}")
        return int(value)

    def vector(
        self, length: int, low: float = -math.inf, high: float = math.inf
    ) -> tuple[float, ...]:
        """A list of ``length`` finite numbers, each in ``[low, high]``."""
        if not isinstance(self.value, list) or len(self.value) != length:
            raise self.error(
                f"expected a list of {length} numbers, got {_kind(self.value)} {self.value!r}"
            )
        return tuple(self.child(str(i), v).real(low, high) for i, v in enumerate(self.value))

    def elements(self) -> Iterator[Node]:
        """The elements of a list (an array of tables included)."""
        if not isinstance(self.value, list):
            raise self.error(f"expected a list, got {_kind(self.value)}")
        for index, value in enumerate(self.value):
            yield self.child(str(index), value)

    def names(self, valid: Sequence[str] | None = None, what: str = "name") -> tuple[str, ...]:
        """A non-empty list of distinct texts, each one of ``valid`` when given."""
        if not isinstance(self.value, list) or not self.value:
            raise self.error(f"expected a non-empty list of {what}s")
        seen: list[str] = []
        for index, item in enumerate(self.value):
            name = self.child(str(index), item).text()
            if name in seen:
                raise self.child(str(index), item).error(f"{what} {name!r} is listed twice")
            if valid is not None and name not in valid:
                hint = close_matches(name, valid)
                raise self.child(str(index), item).error(
                    f"unknown {what} {name!r}"
                    + (f"; did you mean {hint[0]!r}?" if hint else "")
                    + f" (valid: {', '.join(valid)})"
                )
            seen.append(name)
        return tuple(seen)

    def budget(self, metrics: Sequence[str]) -> Budget:
        """A table bounding every one of ``metrics`` (finite positive numbers)."""
        self.table(metrics)
        bounds = {}
        for metric in metrics:
            bounds[metric] = self.require(metric, "a finite positive number").number()
        return Budget(bounds)


def _kind(value: Any) -> str:
    return {dict: "a table", list: "a list", str: "text", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )
