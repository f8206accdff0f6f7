"""JUnit XML of GPU check rows, for CI systems (``shadefit gate --junit``, ``shadefit run
--junit``): one test suite, one test case per row (class ``effect.item.candidate``, name
the check), a failure where a row exceeds its limit."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from ._effect import CheckRow

__all__ = ["junit_xml"]


def junit_xml(
    suite_name: str,
    rows: Sequence[CheckRow],
    properties: Sequence[tuple[str, str]],
    unmet: Sequence[tuple[str, str]] = (),
) -> str:
    """The document: ``rows`` as test cases of the suite ``suite_name``, with
    ``properties`` (name, value) recorded on it; ``unmet`` are budgets no candidate met,
    ``(effect, reason)``, each a failed case named ``budget``."""
    tests = len(rows) + len(unmet)
    failed = sum(not r.passed for r in rows) + len(unmet)
    suite = ET.Element(
        "testsuite",
        name=suite_name,
        tests=str(tests),
        failures=str(failed),
        errors="0",
        skipped="0",
    )
    listed = ET.SubElement(suite, "properties")
    for name, value in properties:
        ET.SubElement(listed, "property", name=name, value=value)
    for row in rows:
        case = ET.SubElement(
            suite,
            "testcase",
            classname=f"{row.effect}.{row.item}.{row.candidate}",
            name=row.check,
            time="0",
        )
        if row.ran_on:  # JUnit's per-case properties (read by GitLab and Jenkins)
            case_properties = ET.SubElement(case, "properties")
            ET.SubElement(case_properties, "property", name="ran_on", value=row.ran_on)
        if not row.passed:
            failure = ET.SubElement(
                case,
                "failure",
                message=f"{row.check} {row.measured:.6g} exceeds {row.limit:.6g}",
                type="BudgetExceeded",
            )
            failure.text = (
                f"{row.item} {row.candidate} ({row.function}): {row.check} = "
                f"{row.measured!r}, limit {row.limit!r}"
            )
    for effect, reason in unmet:
        item = reason.split(":", 1)[0]
        case = ET.SubElement(
            suite, "testcase", classname=f"{effect}.{item}", name="budget", time="0"
        )
        failure = ET.SubElement(case, "failure", message=reason, type="BudgetUnmet")
        failure.text = reason
    root = ET.Element("testsuites", tests=str(tests), failures=str(failed))
    root.append(suite)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
