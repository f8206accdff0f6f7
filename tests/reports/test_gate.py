"""``shadefit gate``: budget files, breaches, JUnit XML, and the exit statuses."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from shadefit import reports
from shadefit.cli import EXIT_BAD_INPUT, EXIT_BREACH, EXIT_OK, main
from shadefit.fresnel import DataError

HEAD = '[fresnel]\nmetals = ["Au"]\nmodels = ["schlick"]\n'
SMALL = """
[gate]
glsl = "300es"

[fresnel]
metals = ["Ag", "Al"]
models = ["schlick", "lazanyi"]

[fresnel.budget]
schlick = { max_abs = 0.25, delta_e = 8.0 }
lazanyi = { max_abs = 0.02, delta_e = 1.0 }

[fresnel.overrides.Al]
lazanyi = { max_abs = 0.001, delta_e = 1.0 }
"""


def write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "budgets.toml"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_shipped_budgets_cover_every_metal_and_model() -> None:
    spec = reports.load_budgets()
    assert spec.source == "data/budgets.toml" and spec.effects == ("fresnel",)
    (fresnel,) = spec.setups
    assert len(fresnel.items) == 13 and all(len(i.budgets) == 6 for i in fresnel.items)
    by_metal = {item.metal: item for item in fresnel.items}
    assert by_metal["Au"].budgets["exact_rgb"]["max_abs"] == 0.06
    assert by_metal["Fe"].budgets["lazanyi"].as_dict() == {"max_abs": 0.02, "delta_e": 1.0}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[gate\n", "not valid TOML"),
        ("[fresnel]\nmetals = []\n", r"line 2: `fresnel.metals`: expected a non-empty list"),
        ('[fresnel]\nmetals = ["Xu"]\n', r"line 2: `fresnel.metals.0`: unknown metal 'Xu'"),
        ('[fresnel]\nmetals = ["Au"]\nmodels = ["shlick"]\n', "did you mean 'schlick'"),
        ('[gate]\nglsl = "100"\n', r"line 2: `gate.glsl`: expected one of 330, 300es, 450"),
        ("[gate]\ncolour = 1\n", r"line 2: `gate.colour`: unknown key"),
        ("[gate]\nmetals = ['Au']\n", r"the layout of shadefit's first gate files"),
        (
            HEAD + "[fresnel.budget]\nschlick = { max_abs = -1, delta_e = 1 }\n",
            r"line 5: `fresnel.budget.schlick.max_abs`: expected a finite positive number",
        ),
        (
            HEAD + "[fresnel.budget]\nschlick = { max_abs = inf, delta_e = 1 }\n",
            r"`fresnel.budget.schlick.max_abs`: expected a finite positive number, got inf",
        ),
        (
            HEAD + '[fresnel.budget]\nschlick = { max_abs = "0.1", delta_e = 1 }\n',
            "expected a positive number, got text '0.1'",
        ),
        (
            HEAD + "[fresnel.budget]\nschlick = { max_abs = 0.1 }\n",
            r"`fresnel.budget.schlick`: missing `delta_e`",
        ),
        (HEAD, "no budget for Au and schlick"),
        (
            HEAD + "[fresnel.overrides.Ag]\nschlick = { max_abs = 1, delta_e = 1 }\n",
            r"line 4: `fresnel.overrides.Ag`: unknown key",
        ),
        ('[fresnel]\nmetals = ["Au", "Au"]\n', r"`fresnel.metals.1`: metal 'Au' is listed twice"),
    ],
)
def test_bad_budget_files_name_file_and_field(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(DataError, match=message) as caught:
        reports.load_budgets(path)
    assert path in str(caught.value)


def test_missing_budget_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["gate", "--budget", str(tmp_path / "none.toml")])
    assert code == EXIT_BAD_INPUT and "none.toml: no such file" in capsys.readouterr().err


@pytest.mark.gl
def test_breach_exits_1_with_junit_and_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    junit, out = tmp_path / "gate.xml", tmp_path / "gate.json"
    code = main(
        ["gate", "--budget", write(tmp_path, SMALL), "--junit", str(junit), "--out", str(out)]
    )
    printed = capsys.readouterr().out
    assert code == EXIT_BREACH
    assert "Al           lazanyi      max_abs" in printed
    assert "FAIL" in printed and "19 passed, 1 failed" in printed
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None and suite.get("tests") == "20" and suite.get("failures") == "1"
    failed = [c for c in suite.iter("testcase") if c.find("failure") is not None]
    assert [(c.get("classname"), c.get("name")) for c in failed] == [
        ("fresnel.Al.lazanyi", "max_abs")
    ]
    data = json.loads(out.read_text())
    assert data["passed"] is False and data["glsl"] == "300es" and data["device"]
    assert len(data["effects"]["fresnel"]["gpu_checks"]) == 4 and len(data["rows"]) == 20
    assert "GPU check max_abs of fresnel_al_lazanyi failed" in data["verdict"]


@pytest.mark.gl
def test_passing_gate_exits_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = SMALL.replace("max_abs = 0.001", "max_abs = 0.02")
    assert main(["gate", "--budget", write(tmp_path, text)]) == EXIT_OK
    assert "20 passed, 0 failed" in capsys.readouterr().out


def test_no_gl_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from shadefit import glrun

    def refuse() -> None:
        raise glrun.GLUnavailableError("no EGL display; apt-get install libegl1 libegl-mesa0")

    monkeypatch.setattr(glrun, "gl_context", refuse)
    code = main(["gate", "--budget", write(tmp_path, SMALL)])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT and "cannot run the GPU checks" in err and "libegl1" in err


def test_a_target_row_names_what_ran_it_in_json_and_junit() -> None:
    """A ``target_<language>`` row's ``ran_on`` (docs/scenes.md "Reading the outputs"):
    a key of its JSON row and a property of its JUnit test case; rows without one have
    neither."""
    from shadefit.reports._junit import junit_xml

    where = "wgpu 0.32.0 (wgpu-native), llvmpipe, Vulkan"
    target = reports.CheckRow(
        "fresnel", "gold", "f82", "fresnel_au_f82", "target_wgsl", 0, 1e-6, where
    )
    own = reports.CheckRow("fresnel", "gold", "f82", "fresnel_au_f82", "parity", 0.0, 1e-5)
    assert target.as_dict()["ran_on"] == where and "ran_on" not in own.as_dict()
    suite = ET.fromstring(junit_xml("t", [target, own], ())).find("testsuite")
    assert suite is not None
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    found = cases["target_wgsl"].find("properties/property")
    assert found is not None and (found.get("name"), found.get("value")) == ("ran_on", where)
    assert cases["parity"].find("properties") is None
