"""meso_ddt: compaction-induced hot spots and ignition in granular explosives.

Implements K. A. Gonthier's reactive compaction model (bulk Eqs. 1-3, energy
localization Eqs. 7-21, steady wave Eqs. 22-25); see ``docs/index.md``.
The Python API (docs/python.md) is the command line's, as functions::

    import meso_ddt as md
    ds = md.run("runs/hmx_piston_85p6.toml", set={"piston.u_p": 100.0})
    th = md.threshold(lo=80, hi=95, N=100)
    fig = md.plot(ds)

The functions are imported on first use, so ``import meso_ddt`` stays fast.
(The steady solver is ``md.steady_wave``: ``meso_ddt.steady`` is its
subpackage.)
"""
from ._version import __version__
from .params import ParameterError, Params

from . import plugin_checks  # noqa: E402,F401  (installs the plug-in registration checks)
API = ("steady_wave", "threshold", "run", "tube_threshold", "sweep", "plot", "parameters", "run_config",
       "sweep_config")
__all__ = ["Params", "ParameterError", "__version__", *API]


def __getattr__(name):
    if name in API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'meso_ddt' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(API))
