"""The schema layer: the line of every dotted key, whatever the TOML layout, against
hand-counted lines of the texts below."""

from __future__ import annotations

import tomllib

import pytest

from shadefit.fresnel import DataError
from shadefit.reports import Node, key_lines

TEXT = "\n".join(
    [
        "# a comment with = and [brackets]",
        'name = "a # not a comment"   # a comment',
        "\"quoted key\" = 'literal # string'",
        'multi = """',
        'key = "inside a string" [x]',
        '"""',
        "list = [",
        "  1,  # one",
        "  { inline = 2, nested = { deep = 3 } },",
        "  [4, 5],",
        "]",
        "dotted.key = 6",
        "",
        "[table]",
        "value = 7",
        "other = [ { a = 8 },",
        "  { b = 9 } ]",
        "",
        "[[shapes]]",
        'kind = "box"',
        "",
        "[[shapes]]",
        'kind = "sphere"',
        "",
        "[table.sub]",
        "z = '''",
        "x = 1",
        "'''",
        "after = 10",
    ]
)

EXPECTED = {
    "name": 2,
    "quoted key": 3,
    "multi": 4,
    "list": 7,
    "list.0": 8,
    "list.1": 9,
    "list.1.inline": 9,
    "list.1.nested.deep": 9,
    "list.2": 10,
    "list.2.1": 10,
    "dotted": 12,
    "dotted.key": 12,
    "table": 14,
    "table.value": 15,
    "table.other.0.a": 16,
    "table.other.1.b": 17,
    "shapes": 19,
    "shapes.0.kind": 20,
    "shapes.1": 22,
    "shapes.1.kind": 23,
    "table.sub": 25,
    "table.sub.z": 26,
    "table.sub.after": 29,
}


def test_every_key_has_its_line() -> None:
    tomllib.loads(TEXT)  # the text is valid TOML
    lines = key_lines(TEXT)
    for key, line in EXPECTED.items():
        assert lines.get(key) == line, key
    assert "key" not in lines and "x" not in lines  # keys inside strings are not keys


def test_errors_name_file_line_and_field() -> None:
    root = Node(tomllib.loads(TEXT), (), "f.toml", key_lines(TEXT))
    other = root.get("table").get("other")
    with pytest.raises(DataError, match=r"^f\.toml, line 17: `table\.other\.1\.b`: expected text"):
        other.child("1", other.value[1]).get("b").text()
    with pytest.raises(DataError, match=r"^f\.toml, line 15: `table\.value`: unknown key; did"):
        root.get("table").table(("valeu", "other", "sub"))
    shapes = root.get("shapes")
    with pytest.raises(DataError, match=r"line 23: `shapes\.1\.kind`: expected one of box"):
        shapes.child("1", shapes.value[1]).get("kind").text(("box",))
    with pytest.raises(DataError, match=r"line 14: `table`: missing `colour`"):
        root.get("table").require("colour", "a table")


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (float("inf"), "expected a finite positive number, got inf"),
        (float("nan"), "expected a finite positive number, got nan"),
        (0, "expected a finite positive number, got 0"),
        (True, "expected a positive number, got a boolean True"),
        ("1", "expected a positive number, got text '1'"),
    ],
)
def test_numbers_are_finite_and_positive(value: object, message: str) -> None:
    with pytest.raises(DataError, match=message):
        Node(value, ("budget", "max_abs"), "f.toml", {}).number()
