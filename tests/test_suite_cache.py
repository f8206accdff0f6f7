"""The suite's kept XLA folders (tests/conftest.py): never shared between processes that
run at once (a second session's worker of the same name gets a temporary folder); their
trimming is tests/data/test_cache.py's."""

from __future__ import annotations

import os
from pathlib import Path

from tests import conftest


def test_a_folder_another_process_holds_is_not_shared(tmp_path: Path) -> None:
    import subprocess
    import sys

    mine = conftest._owned(tmp_path / "gw7")
    assert mine == tmp_path / "gw7"
    probe = (
        "import sys; from pathlib import Path; sys.path.insert(0, sys.argv[1]); "
        "from tests.conftest import _owned; print(_owned(Path(sys.argv[2])))"
    )
    root = str(Path(__file__).resolve().parents[1])
    other = subprocess.run(
        [sys.executable, "-c", probe, root, str(mine)],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.strip()
    assert other and Path(other) != mine and "shadefit-xla-" in other


def test_each_worker_and_its_commands_have_a_folder_of_their_own() -> None:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    assert conftest.TEST_XLA.name == worker or "shadefit-xla-" in conftest.TEST_XLA.name
    assert conftest.COMMAND_XLA != conftest.TEST_XLA
    assert os.environ["JAX_COMPILATION_CACHE_DIR"] == str(conftest.COMMAND_XLA)
    import jax

    assert jax.config.jax_compilation_cache_dir == str(conftest.TEST_XLA)
