"""Scene text the effects' tests share: a 4 × 3 × 4 m room of checker walls, whose
radiance is a closed pattern at every point (so every reflection's reference is exact),
as TOML to put in a scene's text."""

from __future__ import annotations

from pathlib import Path

CHECKER_ROOM = """[room]
min = [-2.0, 0.0, -2.0]
max = [2.0, 3.0, 2.0]
surface = "wall"
[surfaces.wall]
kind = "emitter"
radiance = { pattern = "checker", colours = [[0.9, 0.8, 0.7], [0.1, 0.2, 0.4]], size = 0.5 }
"""


def write_scene(folder: Path, text: str) -> Path:
    """``text`` as ``folder/scene.toml`` (the file a test's run or refusal reads)."""
    path = folder / "scene.toml"
    path.write_text(text, encoding="utf-8")
    return path
