"""Transient Lagrangian Godunov solver of the bulk equations (Eqs. 1-3) in a
piston-driven tube (DESIGN 3).

* :func:`run` - ``run(config) -> xarray.Dataset`` (config: RunConfig, dict or TOML path)
* :func:`run_from_toml` - the ``meso-ddt run`` entry: validate, stream frames
  to netCDF, progress bar on stderr, returns a summary dict
* :func:`load_config`, :func:`config_from_dict`, :class:`RunConfig` - TOML schema

Modules: ``riemann`` (acoustic and exact Riemann solvers), ``muscl``
(limiters), ``boundaries`` (piston drives, wall), ``relaxation`` (SDIRK2
source step, Eqs. 2, 3, 5), ``stepper`` (Strang-split time step, kernels),
``run`` (orchestration), ``writer`` (streaming netCDF), ``config``.
"""
from .config import RunConfig, config_from_dict, load_config
from .run import HealthError, format_summary, run, run_from_toml, simulate

__all__ = ["run", "run_from_toml", "simulate", "load_config", "config_from_dict", "RunConfig",
           "format_summary", "HealthError"]
