"""The documentation stays true: the README fits on a screen; every link of the README and
of docs/ resolves; every file path they name exists; every command-line flag they name
is one the command's ``--help`` lists, and every flag of every command is documented; the
site builds with ``mkdocs build --strict`` (which also fails on a broken anchor)."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from shadefit.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: The README's length at most (issue 30: a newcomer's screen, the rest under docs/).
README_LINES = 200
#: Top-level names a path in the docs may start with (the repository's own).
ROOTS = {
    "shadefit",
    "fresnel",
    "fits",
    "geometry",
    "glrun",
    "reflect",
    "clustering",
    "vpl",
    "reports",
    "data",
    "tests",
    "benchmarks",
    "docs",
    ".ci",
}
#: Flags the docs give to other tools than shadefit, with the tool.
OTHER_FLAGS = {"--strict": "mkdocs build"}
_FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
_SPAN = re.compile(r"`([^`\n]+)`")


def _text(page: Path) -> str:
    return page.read_text(encoding="utf-8")


def _help_flags() -> dict[str, set[str]]:
    """Each command's flags (``""``: the top level), from the parser ``--help`` prints."""
    parser = build_parser()
    out = {"": set(_FLAG.findall(parser.format_help()))}
    for action in parser._subparsers._group_actions:  # type: ignore[union-attr]
        for name, sub in action.choices.items():  # type: ignore[union-attr]
            out[name] = set(_FLAG.findall(sub.format_help()))
    return out


def test_the_readme_fits_on_a_screen() -> None:
    lines = _text(ROOT / "README.md").splitlines()
    assert len(lines) <= README_LINES, len(lines)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_link_resolves(page: Path) -> None:
    for target in _LINK.findall(_text(page)):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0]
        assert (page.parent / path).exists(), f"{page.name}: link to {target!r}"


def _repo_path(token: str, mapping: dict[str, str]) -> str | None:
    """The repository path a code span's token names, or None when it names none."""
    token = token.strip(",;:()").split("::")[0].split("#")[0]
    parts = token.split("/")
    if len(parts) < 2 or parts[0] not in ROOTS or "<" in token or "{" in token:
        return None
    if parts[0] == "shadefit" and f"shadefit.{parts[1]}" in mapping:  # the installed name
        parts = [mapping[f"shadefit.{parts[1]}"], *parts[2:]]
    return "/".join(parts)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_file_path_named_exists(page: Path) -> None:
    pyproject = tomllib.loads(_text(ROOT / "pyproject.toml"))
    mapping = pyproject["tool"]["setuptools"]["package-dir"]
    checked = 0
    for span in _SPAN.findall(_text(page)):
        for token in span.split():
            path = _repo_path(token, mapping)
            if path is None:
                continue
            found = (
                any(ROOT.glob(path)) if any(c in path for c in "*?[") else (ROOT / path).exists()
            )
            assert found, f"{page.name}: `{token}` names no file of the repository"
            checked += 1
    if page.name == "architecture.md":
        assert checked >= 10, checked  # the check reads the spans it means to


def test_every_flag_in_the_docs_is_in_help_and_the_reverse() -> None:
    commands = _help_flags()
    known = set().union(*commands.values())
    documented: set[str] = set()
    for page in PAGES:
        for line in _text(page).splitlines():
            for flag in _FLAG.findall(line):
                if flag in OTHER_FLAGS:
                    assert OTHER_FLAGS[flag].split()[0] in line, f"{page.name}: {line}"
                    continue
                assert flag in known, f"{page.name}: {flag} is no flag of shadefit: {line}"
                documented.add(flag)
    for name, flags in commands.items():
        missing = flags - documented - {"--help"}
        assert not missing, f"shadefit {name}: {sorted(missing)} are not in the docs"


def test_a_command_line_in_the_docs_names_that_commands_flags() -> None:
    """``shadefit gate ... --flag`` in a code span or block: the flag is gate's."""
    commands = _help_flags()
    pattern = re.compile(r"shadefit (" + "|".join(c for c in commands if c) + r")\b(.*)")
    for page in PAGES:
        text = _text(page)
        snippets = _SPAN.findall(text) + re.findall(r"```\w*\n(.*?)```", text, re.S)
        for snippet in snippets:
            for line in snippet.splitlines():
                for name, rest in pattern.findall(line):
                    for flag in _FLAG.findall(rest.split("#")[0]):
                        assert flag in commands[name] | commands[""], f"{page.name}: {line}"


def test_the_site_builds_with_every_link_and_anchor(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs", reason="mkdocs is in the test extras")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    for page in PAGES[1:]:
        assert (tmp_path / page.stem / "index.html").exists() or page.stem == "index"
    assert (tmp_path / "index.html").exists()
