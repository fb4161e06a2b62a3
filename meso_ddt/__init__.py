"""meso_ddt: compaction-induced hot spots and ignition in granular explosives.

Implements K. A. Gonthier's reactive compaction model (bulk Eqs. 1-3, energy
localization Eqs. 7-21, steady wave Eqs. 22-25); see ``docs/index.md``.
"""
from .params import Params, ParameterError

__version__ = "0.1.0"

from . import plugin_checks  # noqa: E402,F401  (installs the plug-in registration checks)
__all__ = ["Params", "ParameterError", "__version__"]
