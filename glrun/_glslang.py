"""GLSL validation with the Khronos reference compiler, glslangValidator (Debian package
glslang-tools), independent of any driver."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from ._errors import ShaderCompileError, ToolMissingError
from ._source import error_lines, numbered

__all__ = ["STAGES", "glslang_validator", "validate_glsl"]

STAGES = ("vert", "frag", "comp")
#: Seconds a validation may take before it counts as hung.
VALIDATOR_TIMEOUT_S = 60


def glslang_validator() -> str:
    """The path of glslangValidator, or an error naming its Debian package."""
    path = shutil.which("glslangValidator")
    if path is None:
        raise ToolMissingError(
            "glslangValidator is not installed (Debian: apt-get install glslang-tools; "
            "`./dev` installs it when run as root)"
        )
    return path


def validate_glsl(source: str, stage: str = "frag", *, name: str = "shader") -> None:
    """Compile ``source`` as one ``stage`` with glslangValidator; raise
    :class:`ShaderCompileError` with the log and the numbered lines it names otherwise.

    A file without ``main`` validates (glslang links only when asked), so a library of
    functions can be checked as emitted.
    """
    if stage not in STAGES:
        raise ValueError(f"`stage` must be one of {', '.join(STAGES)}; got {stage!r}")
    tool = glslang_validator()
    with tempfile.TemporaryDirectory(prefix="shadefit-glslang-") as folder:
        path = Path(folder) / f"{name}.{stage}"
        path.write_text(source, encoding="utf-8")
        result = subprocess.run(
            [tool, str(path)],
            capture_output=True,
            text=True,
            timeout=VALIDATOR_TIMEOUT_S,
            check=False,
        )
    if result.returncode != 0:
        log = (result.stdout + result.stderr).replace(str(path), name).strip()
        raise ShaderCompileError(
            f"{name} ({stage}) does not compile:\n{log}\n\n{numbered(source, error_lines(log))}",
            log,
            source,
        )
