"""Scene text the effects' tests share: a 4 × 3 × 4 m room of checker walls, whose
radiance is a closed pattern at every point (so every reflection's reference is exact),
as TOML to put in a scene's text."""

CHECKER_ROOM = """[room]
min = [-2.0, 0.0, -2.0]
max = [2.0, 3.0, 2.0]
surface = "wall"
[surfaces.wall]
kind = "emitter"
radiance = { pattern = "checker", colours = [[0.9, 0.8, 0.7], [0.1, 0.2, 0.4]], size = 0.5 }
"""
