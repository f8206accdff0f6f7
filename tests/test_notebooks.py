"""The example notebooks under docs/examples/ run from top to bottom in a real Jupyter
kernel (nbclient, ipykernel) without an error, and show what they say they show."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "docs" / "examples").glob("*.ipynb"))
#: Seconds a notebook's cell may run (the scene cell runs the GPU checks on llvmpipe).
CELL_TIMEOUT_S = 600


def test_there_are_notebooks() -> None:
    assert [p.name for p in NOTEBOOKS] == ["quickstart.ipynb"]


@pytest.mark.slow
@pytest.mark.gl
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_notebook_runs(path: Path, tmp_path: Path) -> None:
    import nbclient
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:  # shipped clean: a reader's run makes the outputs
        assert cell.cell_type != "code" or not cell.outputs, "commit the notebook without outputs"
    client = nbclient.NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # raises CellExecutionError, with the cell and its traceback
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1  # the curves and the errors
    assert "float3 fresnel_au(float cos_theta)" in text  # the emitted HLSL
    assert "all budgets met, GPU checks passed" in text
    assert list(tmp_path.iterdir()) == []  # the scene's run wrote nothing
