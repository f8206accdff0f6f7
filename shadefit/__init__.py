"""shadefit: fit, emit and validate real-time Fresnel and reflection approximations.

The command line lives in :mod:`shadefit.cli`; the physics in the packages ``fresnel``
(and, as they come, ``reflect``, ``clustering``, ``vpl``), fitting in ``fits``.
"""

from importlib import metadata

try:
    __version__ = metadata.version("shadefit")
except metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"
