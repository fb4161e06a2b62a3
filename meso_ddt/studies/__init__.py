"""Parameter studies: steady ignition thresholds and sensitivity sweeps on
``dask.distributed`` (the paper's Fig. 7; README, Sweeps (Fig. 7) on Dask).

A sweep config (TOML) holds one or more named sweeps; each varies one
parameter, or a grid of several, around a baseline::

    title = "Fig. 7"
    [params]                 # baseline: Params fields (SI units)
    R = 25.0e-6
    [solver]                 # all optional, defaults shown
    N = 100                  # radial cells of the sphere
    tol = 0.01               # bisection tolerance on u_p (m/s)
    lo = 1.0                 # bisection bracket (m/s): lo must not ignite
    hi = 1000.0              #   hi is doubled (up to 64x) until it ignites
    u_p_ref = 85.6           # piston speed of the inert reference solve (m/s)
    # ... and any SteadyOptions field: t_obs, T_cut, rtol, atol, max_steps, ...
    [[sweep]]
    name = "a"               # netCDF group name
    label = "contacts per grain"
    values.gamma = [1, 2, 3]                  # a list, or
    # values.gamma = { linspace = [1, 14, 14] }   (start, stop, num), or
    # values.R = { geomspace = [2.5e-6, 1e-4, 9] }
    # values.PY_over_Y = [2, 3]   (a second parameter makes a grid)
    [sweep.params]           # optional baseline changes for this sweep only
    phi0 = 0.655

For every point the worker computes (variables of the sweep's Dataset, on
dimensions named as the swept ``Params`` fields):

``u_p_threshold``, ``u_p_lo``, ``u_p_hi``, ``n_solves``
    ignition threshold by bisection (:func:`meso_ddt.steady.threshold`):
    ``u_p_lo`` does not ignite, ``u_p_hi`` does, the threshold is their
    midpoint;
``D``, ``phi_f``, ``P_s_f``
    the steady end state at the threshold speed;
``T_hat_peak``
    the inert peak centre hot-spot temperature at ``u_p_ref`` (the paper's
    735.5 K at 85.6 m/s for the baseline);
``T_hat_peak_threshold``
    the inert peak centre hot-spot temperature at the threshold speed;
``error``
    empty if the point succeeded, else ``"ExceptionType: message"``; the
    numbers it did not reach are NaN.

File layout: one netCDF4 group per sweep (``xarray.open_datatree(path)``,
or :func:`open_sweeps`), the CF global attributes (docs/output.md) on the root,
with ``meso_ddt_kind = "sweep"``.

Resume: results are written while the sweep runs (atomically, tmp file +
rename; at most every ``checkpoint_interval`` seconds, default 2, a
top-level config key; and always when the run ends, fails or is
interrupted by Ctrl-C, so Ctrl-C loses nothing and a hard kill loses at
most the last interval). Running again with the same output
file computes only the points not done. A point is *done* when its
``u_p_threshold`` is finite or its ``error`` is non-empty: recorded
failures are kept, not retried (set ``retry_failed = true`` at the top of
the config to retry them); NaN with no error means "not done". Points are
matched by their parameter values, so values may be added to a sweep; a
sweep whose baseline or solver settings changed is refused (choose another
output file). Groups of the old file that the config no longer names are
kept.

Determinism: a point's result depends only on its parameters (fixed
bisection bracket, no random numbers), so results are identical whatever
the cluster, the number of workers or the order the points complete in.

Modules, one job each: ``config`` (the TOML file, validated at once),
``worker`` (one point, on a worker), ``store`` (Datasets, resume, the
file), ``cluster`` (where the work runs), ``driver`` (the run loop).
"""
from ..output import VAR_ATTRS
from .cluster import LOCAL_SCHEDULER_KWARGS, connect, make_security
from .config import SweepConfig, SweepSpec, load_config, parse_config
from .driver import run_sweeps
from .store import FLOAT_VARS, KIND, empty_dataset, is_sweep_file, open_sweeps, summary_table, write_sweeps
from .worker import compute_point, warm_worker

__all__ = ["SweepSpec", "SweepConfig", "parse_config", "load_config", "compute_point",
           "run_sweeps", "make_security", "connect", "open_sweeps", "is_sweep_file", "summary_table",
           "write_sweeps", "empty_dataset", "FLOAT_VARS", "KIND", "VAR_ATTRS", "LOCAL_SCHEDULER_KWARGS",
           "warm_worker"]
