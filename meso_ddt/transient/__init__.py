"""Transient Lagrangian Godunov solver of the bulk equations (Eqs. 1-3) in a
piston-driven tube, a hot-spot sphere in every cell (docs/numerics.md).

* :class:`TubeRun` - one run: configure, then ``run()``
* :func:`run` - ``run(config) -> xarray.Dataset`` (config: RunConfig, dict or TOML path)
* :func:`run_from_toml` - the ``meso-ddt run`` entry
* :func:`load_config`, :func:`config_from_dict`, :class:`RunConfig` - the TOML schema

Modules, one job each: ``state`` (named rows), ``riemann`` (acoustic
solver), ``muscl`` (limiters), ``boundaries`` (piston and wall faces),
``drives`` (drive tables), ``relaxation`` (SDIRK2 source step, Eqs. 2, 3,
5), ``hydro`` (hydro step, Eq. 1), ``bulk`` (the bulk state, the stage
record the spheres read, the interface of a scheme), ``schemes`` (the
registry of ``run.scheme``), ``stepper`` (Strang step and chunk
kernel, ExplicitBulk: ``run.scheme = "explicit"``), ``implicit`` (TR-BDF2 with the
compaction relaxation in one Newton solve, adaptive large steps,
ImplicitBulk: ``run.scheme = "implicit"``, the default; a package, one
module per job), ``steady_compare``
(measurements against the steady wave), ``spheres`` (every cell's sphere), ``zones`` (ignition log),
``fields`` and ``writer`` (frames), ``checkpoint`` (restart files),
``tuberun`` (the run), ``threshold`` (tube threshold), ``config``.
"""
from .config import RunConfig, config_from_dict, load_config
from .bulk import SolverFailure
from .tuberun import HealthError, TubeRun, run, run_from_toml

__all__ = ["TubeRun", "run", "run_from_toml", "load_config", "config_from_dict", "RunConfig",
           "HealthError", "SolverFailure"]
