"""shadefit: fit, emit and validate real-time Fresnel and reflection approximations.

One installed namespace: the physics in ``shadefit.fresnel``, ``shadefit.reflect``,
``shadefit.clustering`` and ``shadefit.vpl``, their shared geometry in
``shadefit.geometry``, fitting and emission in ``shadefit.fits``, the GL runner in
``shadefit.glrun``, runs and reports in ``shadefit.reports``, the shipped data in
``shadefit.data``, the command line in :mod:`shadefit.cli`.

The main jobs as functions that return values (:mod:`shadefit._api`, imported on first
use so that ``import shadefit`` and the command line stay light):

- :func:`load_metal` — a metal by key, ``key@dataset`` or file;
- :func:`reflectance` — its exact reflectance, RGB or spectral;
- :func:`fit` — a model's float32 parameters and errors (:class:`Fit`);
- :func:`emit` — the shader source in GLSL, HLSL, Metal or WGSL;
- :func:`run_scene` — a scene's run, returning what results.json holds.
"""

from __future__ import annotations

from importlib import metadata
from typing import TYPE_CHECKING

from ._lazy import attach

try:
    __version__ = metadata.version("shadefit")
except metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

# The API, loaded from shadefit._api on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._api import ColourSettings as ColourSettings
    from ._api import Fit as Fit
    from ._api import FitErrors as FitErrors
    from ._api import Metal as Metal
    from ._api import ModelFit as ModelFit
    from ._api import emit as emit
    from ._api import fit as fit
    from ._api import load_metal as load_metal
    from ._api import reflectance as reflectance
    from ._api import run_scene as run_scene

__getattr__, __dir__, _API = attach(__name__, __file__)
__all__ = ["__version__", *_API]
