"""Thesis II's knobs, as scene files and results name them (DESIGN.md "II."): a lookup
method and its counts. This module imports nothing heavy, so a scene's methods are
checked before any work.

The grammar (every error states it, and the range of each count):

- ``classical``, ``box``: no count;
- ``fixed_point:N``, ``secant:N``: ``N`` steps after the first guess (0–64);
- ``guarded:N``: ``N`` steps of the fixed point until two iterates' residuals change
  sign, then of regula falsi inside that bracket (not in the thesis: the plain iteration
  oscillates at depth discontinuities), with the fixed point's reads;
- ``robust:STEPSxN``: a linear search of ``STEPS`` points (1–256) that brackets the root,
  then ``N`` regula falsi steps (1–64).

A bare ``fixed_point``, ``guarded``, ``secant`` or ``robust`` is refused: its count is
part of what is measured and chosen, so every output names it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = [
    "BUDGET_METRICS",
    "EXIT_METHODS",
    "KNOB_GRAMMAR",
    "METHODS",
    "REFRACT_GRAMMAR",
    "Method",
    "RefractMethod",
    "fetches",
]

#: The methods, in order of cost.
METHODS = ("classical", "box", "fixed_point", "guarded", "secant", "robust")
#: What a reflect budget bounds: the 99th-percentile hit-point angle (degrees) and the
#: radiance RMSE over the reflector's pixels.
BUDGET_METRICS = ("p99_angle", "radiance_rmse")
#: Largest step count of the searches, and largest linear search.
MAX_ITERATIONS = 64
MAX_STEPS = 256
KNOB_GRAMMAR = (
    "a method is classical, box, fixed_point:N, guarded:N or secant:N "
    f"(N 0–{MAX_ITERATIONS} steps), "
    f"or robust:STEPSxN (STEPS 1–{MAX_STEPS} search points, N 1–{MAX_ITERATIONS} steps)"
)
_COUNT = re.compile(r"^[0-9]{1,6}$")


@dataclass(frozen=True)
class Method:
    """A method and its knobs: ``iterations`` (fixed-point, secant and regula falsi
    steps) and ``steps`` (the robust variant's linear search)."""

    name: str
    iterations: int = 0
    steps: int = 0

    def __post_init__(self) -> None:
        if self.name not in METHODS:
            raise ValueError(f"unknown method {self.name!r}; {KNOB_GRAMMAR}")
        if self.name in ("classical", "box"):
            if self.iterations or self.steps:
                raise ValueError(f"{self.name} has no counts; {KNOB_GRAMMAR}")
        elif self.name in ("fixed_point", "guarded", "secant"):
            if self.steps:
                raise ValueError(f"{self.name} has no linear search; {KNOB_GRAMMAR}")
            if not 0 <= self.iterations <= MAX_ITERATIONS:
                raise ValueError(
                    f"{self.name}:{self.iterations}: N is 0–{MAX_ITERATIONS}; {KNOB_GRAMMAR}"
                )
        elif not (1 <= self.steps <= MAX_STEPS and 1 <= self.iterations <= MAX_ITERATIONS):
            raise ValueError(
                f"robust:{self.steps}x{self.iterations}: STEPS is 1–{MAX_STEPS} and N is "
                f"1–{MAX_ITERATIONS}; {KNOB_GRAMMAR}"
            )

    @property
    def knob(self) -> str:
        """``fixed_point:2``, ``robust:8x2``, ``classical``."""
        if self.name == "robust":
            return f"robust:{self.steps}x{self.iterations}"
        if self.name in ("fixed_point", "guarded", "secant"):
            return f"{self.name}:{self.iterations}"
        return self.name

    @classmethod
    def parse(cls, knob: str) -> Method:
        """The method of a knob of :data:`KNOB_GRAMMAR`; a ValueError says what is wrong
        with it and states the grammar."""
        name, colon, rest = knob.partition(":")
        if name not in METHODS:
            raise ValueError(f"unknown method {name!r}; {KNOB_GRAMMAR}")
        if name in ("classical", "box"):
            if colon:
                raise ValueError(f"{knob!r}: {name} has no counts; {KNOB_GRAMMAR}")
            return cls(name)
        if not colon:
            form = "robust:STEPSxN" if name == "robust" else f"{name}:N"
            raise ValueError(f"{knob!r}: give {name}'s counts as {form}; {KNOB_GRAMMAR}")
        if name == "robust":
            steps, times, iterations = rest.partition("x")
            if not times or not _COUNT.match(steps) or not _COUNT.match(iterations):
                raise ValueError(
                    f"{knob!r}: expected robust:STEPSxN with whole numbers; {KNOB_GRAMMAR}"
                )
            return cls(name, int(iterations), int(steps))
        if not _COUNT.match(rest):
            raise ValueError(f"{knob!r}: expected {name}:N with a whole number N; {KNOB_GRAMMAR}")
        return cls(name, int(rest))


def fetches(method: Method) -> int:
    """Cube-map reads per pixel, counted in the GLSL: the cost the choice ranks by (each
    read returns radiance and distance together, so the last guess's read gives the
    radiance)."""
    if method.name in ("classical", "box"):
        return 1
    if method.name in ("fixed_point", "guarded"):
        return method.iterations + 2  # |r|, one per step, the radiance
    if method.name == "secant":
        return method.iterations + 3  # |r|, f(d0), f(d1), one per further step, radiance
    return method.steps + method.iterations + 1  # search points, further steps, radiance


#: The exit methods: the searches of thesis II on the glass's own map (classical, which
#: reads no distance, cannot find an exit).
EXIT_METHODS = ("box", "fixed_point", "guarded", "secant", "robust")
REFRACT_GRAMMAR = (
    "a refraction method is classical (one refraction, the room's map read as if "
    "infinitely far) or EXIT/ENVIRONMENT: the search for the exit on the glass's own map "
    "(box, fixed_point:N, guarded:N, secant:N or robust:STEPSxN) and the lookup from the "
    f"exit on the room's map, e.g. secant:2/fixed_point:2 ({KNOB_GRAMMAR})"
)
_KNOB = re.compile(r"^[a-z_]+(:[0-9x]{1,13})?/[a-z_]+(:[0-9x]{1,13})?$")


@dataclass(frozen=True)
class RefractMethod:
    """A refraction method: the exit search on the glass's map (``None``: classical)
    and the environment lookup on the room's map."""

    exit: Method | None
    environment: Method

    def __post_init__(self) -> None:
        if self.exit is None:
            if self.environment != Method("classical"):
                raise ValueError(
                    f"classical refraction reads the map classically; {REFRACT_GRAMMAR}"
                )
        elif self.exit.name not in EXIT_METHODS:
            raise ValueError(
                f"{self.exit.knob} cannot find an exit (it reads no distance); {REFRACT_GRAMMAR}"
            )

    @property
    def knob(self) -> str:
        """``classical`` or ``secant:2/fixed_point:2``."""
        if self.exit is None:
            return "classical"
        return f"{self.exit.knob}/{self.environment.knob}"

    @classmethod
    def parse(cls, knob: str) -> RefractMethod:
        """The method of a knob of :data:`REFRACT_GRAMMAR`; a ValueError says what is
        wrong and states the grammar."""
        if knob == "classical":
            return cls(None, Method("classical"))
        if not _KNOB.match(knob):
            raise ValueError(f"{knob!r}: expected EXIT/ENVIRONMENT; {REFRACT_GRAMMAR}")
        exit_knob, _, environment_knob = knob.partition("/")
        try:
            return cls(Method.parse(exit_knob), Method.parse(environment_knob))
        except ValueError as error:
            raise ValueError(f"{knob!r}: {error}") from None

    def fetches(self) -> int:
        """Cube-map reads per channel of a ray that leaves after one piece inside: the
        exit search's (its last read is the normal's) and the environment's."""
        if self.exit is None:
            return 1
        return fetches(self.exit) + fetches(self.environment)

    def pixel_fetches(self) -> int:
        """Cube-map reads per pixel: three channels' transmitted rays (one piece inside
        each) and the reflection's lookup (the cost the choice ranks by)."""
        return 3 * self.fetches() + fetches(self.environment)
