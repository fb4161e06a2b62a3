"""Steady wave-frame solver (paper Eqs. 22-25, docs/model.md, section 7).

* :func:`end_state` - jump conditions: D, phi_f, P_s (both EOS)
* :func:`solve` - bulk wave + one hot-spot sphere along a particle path
* :func:`threshold` - ignition threshold piston speed by bisection
"""
from .endstate import EndState, end_state
from .solver import SteadyOptions, SteadySolverError, ignites, solve
from .threshold import ThresholdResult, threshold

__all__ = ["EndState", "end_state", "solve", "ignites", "threshold", "ThresholdResult",
           "SteadyOptions", "SteadySolverError"]
