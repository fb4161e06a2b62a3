"""Parameter studies: steady ignition thresholds and sensitivity sweeps on
``dask.distributed`` (DESIGN 6; the paper's Fig. 7).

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
or :func:`open_sweeps`), the CF global attributes (DESIGN 6) on the root,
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
"""
from __future__ import annotations

import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
import uuid
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .output import VAR_ATTRS, check_writable, global_attrs, nc_attr
from .params import DEFAULT, ParameterError, check_value, param_spec, unknown_message

KIND = "sweep"
FLOAT_VARS = ("u_p_threshold", "u_p_lo", "u_p_hi", "n_solves", "D", "phi_f", "P_s_f",
              "T_hat_peak", "T_hat_peak_threshold")
RESULT_ATTRS = {
    "u_p_threshold": ("m s-1", "ignition threshold piston speed (bisection midpoint)"),
    "u_p_lo": ("m s-1", "highest piston speed found not to ignite"),
    "u_p_hi": ("m s-1", "lowest piston speed found to ignite"),
    "n_solves": ("1", "steady solves used by the bisection"),
    "D": ("m s-1", "compaction wave speed at the threshold"),
    "phi_f": ("1", "compacted solid volume fraction at the threshold"),
    "P_s_f": ("Pa", "compacted solid pressure at the threshold"),
    "T_hat_peak": ("K", "peak centre hot-spot temperature, inert, at u_p_ref"),
    "T_hat_peak_threshold": ("K", "peak centre hot-spot temperature, inert, at the threshold"),
    "error": ("", "error message of a failed point (empty if it succeeded)"),
}
SOLVER_DEFAULTS = {"N": 100, "tol": 0.01, "lo": 1.0, "hi": 1000.0, "u_p_ref": 85.6}
TOP_KEYS = ("title", "description", "params", "solver", "sweep", "retry_failed",
            "checkpoint_interval")
SWEEP_KEYS = ("name", "label", "values", "params")
# the scheduler serves /health etc. over HTTP even with the dashboard off: keep
# it on 127.0.0.1 on a free port (not 8787, which another cluster may hold)
LOCAL_SCHEDULER_KWARGS = {"dashboard_address": "127.0.0.1:0"}
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _steady_option_names():
    from .steady import SteadyOptions
    return tuple(n for n in SteadyOptions.__dataclass_fields__ if n != "N")


# ----------------------------------------------------------------------
# configuration
@dataclass(frozen=True)
class SweepSpec:
    """One named sweep: ``axes`` maps each swept ``Params`` field to its
    values (a grid when there are several); ``params`` are the baseline
    changes (global ``[params]`` merged with the sweep's own)."""

    name: str
    axes: dict
    params: dict
    label: str = ""

    @property
    def shape(self):
        return tuple(len(v) for v in self.axes.values())

    @property
    def size(self):
        return int(np.prod(self.shape))

    def point(self, index) -> dict:
        """Baseline changes of the point at grid ``index`` (a tuple)."""
        ch = dict(self.params)
        for (name, vals), i in zip(self.axes.items(), index):
            ch[name] = float(vals[i])
        return ch

    def settings(self, solver: dict) -> str:
        """Everything the results depend on besides the swept values (JSON)."""
        return json.dumps({"params": self.params, "solver": solver,
                           "parameters": list(self.axes)}, sort_keys=True)


@dataclass(frozen=True)
class SweepConfig:
    sweeps: tuple
    solver: dict
    title: str = "meso_ddt ignition-threshold sweep"
    retry_failed: bool = False
    checkpoint_interval: float = 2.0
    path: str = ""
    resolved: dict = field(default_factory=dict, repr=False)

    @property
    def n_points(self):
        return sum(s.size for s in self.sweeps)


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _axis_values(where: str, name: str, spec, errors: list):
    if isinstance(spec, list):
        if not spec:
            errors.append(f"{where}.values.{name} is empty: give at least one value")
            return None
        bad = [v for v in spec if not _is_num(v)]
        if bad:
            errors.append(f"{where}.values.{name} = {bad[0]!r} is not a finite number")
            return None
        vals = np.asarray(spec, dtype=float)
    elif isinstance(spec, dict):
        kinds = [k for k in spec if k in ("linspace", "geomspace")]
        if len(kinds) != 1 or len(spec) != 1:
            errors.append(f"{where}.values.{name} = {spec!r} is not allowed: must be a list of "
                          f"numbers, {{linspace = [start, stop, num]}} or {{geomspace = [start, stop, num]}}")
            return None
        kind = kinds[0]
        args = spec[kind]
        if not (isinstance(args, list) and len(args) == 3 and all(_is_num(a) for a in args)
                and float(args[2]).is_integer() and args[2] >= 1):
            errors.append(f"{where}.values.{name}.{kind} = {args!r} is not allowed: must be "
                          f"[start, stop, num] with finite start, stop and an integer num >= 1")
            return None
        a, b, n = float(args[0]), float(args[1]), int(args[2])
        if kind == "geomspace":
            if not (a > 0 and b > 0):
                errors.append(f"{where}.values.{name}.geomspace = {args!r} is not allowed: "
                              f"start and stop must be > 0")
                return None
            vals = np.geomspace(a, b, n)
        else:
            vals = np.linspace(a, b, n)
    else:
        errors.append(f"{where}.values.{name} = {spec!r} is not allowed: must be a list of numbers "
                      f"or a {{linspace = [start, stop, num]}} table")
        return None
    if len(np.unique(vals)) != len(vals):
        errors.append(f"{where}.values.{name} has repeated values: each value must appear once")
        return None
    return vals


def _check_params_table(where: str, table, errors: list) -> dict:
    if not isinstance(table, dict):
        errors.append(f"{where} = {table!r} is not a table of parameter = value")
        return {}
    out = {}
    for k, v in table.items():
        if param_spec(k) is None:
            errors.append(f"{where}: {unknown_message(k)}")
            continue
        if isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        msg = check_value(k, v)
        if msg:
            errors.append(f"{where}: {msg}")
            continue
        out[k] = v
    return out


def parse_config(doc: dict, path: str = "") -> SweepConfig:
    """Validate a parsed sweep config; raise :class:`ParameterError` with
    one line per problem."""
    errors: list[str] = []
    for k in doc:
        if k not in TOP_KEYS:
            errors.append(f"unknown key {k!r} in sweep config: allowed are {', '.join(TOP_KEYS)}")
    base = _check_params_table("[params]", doc.get("params", {}), errors)

    solver = dict(SOLVER_DEFAULTS)
    opt_names = _steady_option_names()
    stable = doc.get("solver", {})
    if not isinstance(stable, dict):
        errors.append("[solver] must be a table")
        stable = {}
    for k, v in stable.items():
        if k not in SOLVER_DEFAULTS and k not in opt_names:
            errors.append(f"unknown solver option {k!r}: allowed are "
                          f"{', '.join(list(SOLVER_DEFAULTS) + list(opt_names))}")
            continue
        if k == "u_p_ref" and v is False:
            solver[k] = None
            continue
        if not _is_num(v) or v <= 0:
            errors.append(f"[solver] {k} = {v!r} is out of range: must be a number > 0")
            continue
        if k in ("N", "max_steps"):
            if not float(v).is_integer() or (k == "N" and v < 2):
                errors.append(f"[solver] {k} = {v!r} is out of range: must be an integer"
                              + (" >= 2" if k == "N" else " >= 1"))
                continue
            v = int(v)
        else:
            v = float(v)
        solver[k] = v
    if _is_num(solver["lo"]) and _is_num(solver["hi"]) and not solver["lo"] < solver["hi"]:
        errors.append(f"[solver] bracket lo = {solver['lo']!r}, hi = {solver['hi']!r} is not "
                      f"allowed: need 0 < lo < hi (m/s)")

    raw = doc.get("sweep")
    if isinstance(raw, dict):
        raw = [raw]
    if not raw or not isinstance(raw, list):
        errors.append("the sweep config has no [[sweep]] tables: give at least one")
        raw = []
    sweeps, names = [], set()
    for i, s in enumerate(raw):
        where = f"[[sweep]] #{i + 1}"
        if not isinstance(s, dict):
            errors.append(f"{where} is not a table")
            continue
        for k in s:
            if k not in SWEEP_KEYS:
                errors.append(f"{where}: unknown key {k!r}: allowed are {', '.join(SWEEP_KEYS)}")
        name = s.get("name", f"sweep{i + 1}")
        if not (isinstance(name, str) and _NAME_RE.match(name)):
            errors.append(f"{where}: name = {name!r} is not allowed: must start with a letter and "
                          f"hold only letters, digits and '_'")
            continue
        where = f"sweep {name!r}"
        if name in names:
            errors.append(f"{where}: the name is used twice: sweep names must be unique")
            continue
        names.add(name)
        own = _check_params_table(f"{where} params", s.get("params", {}), errors)
        values = s.get("values")
        if not isinstance(values, dict) or not values:
            errors.append(f"{where}: no values: give values.<parameter> = [...] for one or more "
                          f"parameters")
            continue
        axes = {}
        for pname, spec in values.items():
            if param_spec(pname) is None:
                errors.append(f"{where}: {unknown_message(pname)}")
                continue
            if param_spec(pname).kind != "float":
                errors.append(f"{where}: parameter {pname!r} is not numeric and cannot be swept")
                continue
            if pname in own:
                errors.append(f"{where}: parameter {pname!r} is both swept and set in its params")
                continue
            vals = _axis_values(where, pname, spec, errors)
            if vals is not None:
                axes[pname] = vals
        if len(axes) != len(values):
            continue
        spec = SweepSpec(name, axes, {**base, **own}, str(s.get("label", "")))
        sweeps.append(spec)
    # every point must make valid Params (out-of-range values are bad input,
    # not failed points); report the first few
    if not errors:
        perr = []
        for spec in sweeps:
            for name, vals in spec.axes.items():
                for v in vals:
                    msg = check_value(name, float(v))
                    if msg:
                        perr.append(f"sweep {spec.name!r}: {msg}")
            try:
                DEFAULT.replace(**spec.params)
            except ParameterError as e:
                perr.extend(f"sweep {spec.name!r}: {m}" for m in e.errors)
            if not perr:
                for idx in itertools.product(*(range(n) for n in spec.shape)):
                    try:
                        DEFAULT.replace(**spec.point(idx))
                    except ParameterError as e:
                        perr.extend(f"sweep {spec.name!r} point {spec.point(idx)}: {m}"
                                    for m in e.errors)
                    if len(perr) >= 5:
                        break
        errors.extend(perr[:5])
    retry = doc.get("retry_failed", False)
    if not isinstance(retry, bool):
        errors.append(f"retry_failed = {retry!r} is not allowed: must be true or false")
    ci = doc.get("checkpoint_interval", 2.0)
    if not (_is_num(ci) and ci >= 0):
        errors.append(f"checkpoint_interval = {ci!r} is out of range: must be >= 0 s")
    title = doc.get("title", "meso_ddt ignition-threshold sweep")
    if errors:
        raise ParameterError(errors)
    resolved = {"title": str(title), "retry_failed": retry, "checkpoint_interval": float(ci),
                "params": base, "solver": {k: v for k, v in solver.items() if v is not None},
                "sweep": [{"name": s.name, "label": s.label, "params": s.params,
                           "values": {k: [float(x) for x in v] for k, v in s.axes.items()}}
                          for s in sweeps]}
    return SweepConfig(tuple(sweeps), solver, str(title), retry, float(ci), path, resolved)


def load_config(path: str) -> SweepConfig:
    """Read and validate a sweep config file."""
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError([f"config = {path!r}: no such file"]) from None
    except OSError as e:
        raise ParameterError([f"config = {path!r}: cannot read: {e.strerror or e}"]) from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterError([f"config = {path!r} is not valid TOML: {e}"]) from None
    return parse_config(doc, path)


# ----------------------------------------------------------------------
# the work of one point (runs on a worker)
def compute_point(changes: dict, solver: dict) -> dict:
    """Threshold and summary figures for the baseline changed by ``changes``.
    Never raises: a failure is returned as ``error`` with the numbers it
    did not reach left NaN."""
    out = {v: math.nan for v in FLOAT_VARS}
    out["error"] = ""
    try:
        from .steady import end_state, solve, threshold
        p = DEFAULT.replace(**changes)
        opts = {k: v for k, v in solver.items() if k not in SOLVER_DEFAULTS}
        N = solver["N"]
        u_ref = solver.get("u_p_ref")
        if u_ref:
            ds = solve(u_ref, p, inert=True, N=N, record=False, **opts)
            out["T_hat_peak"] = float(ds.attrs["T_hat_peak"])
        r = threshold(p, N=N, tol=solver["tol"], lo=solver["lo"], hi=solver["hi"], **opts)
        out.update(u_p_threshold=float(r.u_p_threshold), u_p_lo=float(r.u_p_lo),
                   u_p_hi=float(r.u_p_hi), n_solves=float(r.n_solves))
        es = end_state(r.u_p_threshold, p)
        out.update(D=float(es.D), phi_f=float(es.phi_f), P_s_f=float(es.P_s_f))
        ds = solve(r.u_p_threshold, p, inert=True, N=N, record=False, **opts)
        out["T_hat_peak_threshold"] = float(ds.attrs["T_hat_peak"])
    except Exception as e:  # noqa: BLE001 - a failed point is data, not a crash
        msg = " ".join(str(e).split()) or repr(e)
        out["error"] = f"{type(e).__name__}: {msg}"
    return out


def _warm_worker() -> int:
    """Import and JIT-load the steady kernels once per worker process."""
    from .steady import solve, threshold
    threshold(DEFAULT, N=8, tol=50.0)
    solve(85.6, DEFAULT, inert=True, N=8, record=False)
    return os.getpid()


# ----------------------------------------------------------------------
# datasets
def empty_dataset(spec: SweepSpec, solver: dict) -> xr.Dataset:
    dims = tuple(spec.axes)
    coords = {}
    for name, vals in spec.axes.items():
        sp = param_spec(name)
        coords[name] = (name, np.asarray(vals, float), {"units": sp.units or "1", "long_name": sp.long_name})
    data = {}
    for v in FLOAT_VARS:
        units, ln = RESULT_ATTRS[v]
        data[v] = (dims, np.full(spec.shape, np.nan), {"units": units, "long_name": ln})
    data["error"] = (dims, np.full(spec.shape, "", dtype=object),
                     {"long_name": RESULT_ATTRS["error"][1]})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs = {"sweep_name": spec.name, "label": spec.label, "parameters": " ".join(dims),
                "settings": spec.settings(solver), "N": solver["N"], "tol": solver["tol"],
                "u_p_ref": solver.get("u_p_ref") or math.nan,
                "baseline": json.dumps(spec.params, sort_keys=True)}
    return ds


def point_done(ds: xr.Dataset, index, retry_failed: bool = False) -> bool:
    err = str(ds["error"].values[index])
    if err:
        return not retry_failed
    return bool(np.isfinite(ds["u_p_threshold"].values[index]))


def _merge_old(new: xr.Dataset, old: xr.Dataset, spec: SweepSpec) -> None:
    """Copy the old results of points with the same parameter values."""
    lookup = []
    for name, vals in spec.axes.items():
        if name not in old.dims:
            return
        oldv = {float(x): j for j, x in enumerate(old[name].values)}
        lookup.append([oldv.get(float(x)) for x in vals])
    for idx in itertools.product(*(range(n) for n in spec.shape)):
        jdx = tuple(lookup[a][i] for a, i in enumerate(idx))
        if any(j is None for j in jdx):
            continue
        for v in FLOAT_VARS:
            if v in old:
                new[v].values[idx] = old[v].values[jdx]
        if "error" in old:
            new["error"].values[idx] = str(old["error"].values[jdx])


def open_sweeps(path: str) -> dict:
    """The sweeps of a sweep file as ``{name: Dataset}`` (loaded, file closed),
    with the root attributes under the key ``"/"`` as a Dataset."""
    tree = xr.open_datatree(path, engine="netcdf4")
    try:
        tree.load()
        out = {"/": tree.to_dataset().copy()}
        for name, node in tree.children.items():
            ds = node.to_dataset().copy()
            if "error" in ds:
                ds["error"] = ds["error"].astype(object)
            out[name] = ds
    finally:
        tree.close()
    return out


def is_sweep_file(path: str) -> bool:
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.attrs.get("meso_ddt_kind") == KIND
    except Exception:  # noqa: BLE001
        return False


def _write(path: str, root_attrs: dict, sweeps: dict) -> None:
    """Atomic write of all sweeps as netCDF4 groups (tmp file + rename).

    Written with netCDF4 directly: xarray's writer takes a cluster-wide
    lock through the dask scheduler while a distributed Client is active
    (about 0.2-1 s per write), and this file has a single writer."""
    import netCDF4
    tmp = f"{path}.part{os.getpid()}"
    try:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            for k, v in root_attrs.items():
                nc.setncattr(k, nc_attr(v))
            for name, ds in sweeps.items():
                g = nc.createGroup(name)
                for k, v in ds.attrs.items():
                    g.setncattr(k, nc_attr(v))
                for d in ds.dims:
                    g.createDimension(d, ds.sizes[d])
                for c in ds.coords:
                    var = g.createVariable(c, "f8", ds[c].dims)       # no _FillValue (CF)
                    var[:] = ds[c].values
                    var.setncatts({k: nc_attr(v) for k, v in ds[c].attrs.items()})
                for vname, da in ds.data_vars.items():
                    if vname == "error" or da.dtype.kind in "OUS":
                        var = g.createVariable(vname, str, da.dims)
                        vals = np.array([str(x) for x in da.values.ravel()], dtype=object)
                        var[...] = vals.reshape(da.shape)
                    else:
                        var = g.createVariable(vname, "f8", da.dims, fill_value=False)
                        var[...] = da.values
                    var.setncatts({k: nc_attr(v) for k, v in da.attrs.items()
                                   if k != "_FillValue"})
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


# ----------------------------------------------------------------------
class _Bar:
    """A plain text progress bar on stderr."""

    def __init__(self, total: int, enabled: bool, width: int = 30):
        self.total, self.enabled, self.width = total, enabled, width
        self.t0 = time.perf_counter()
        self.last = -1.0
        self.tty = enabled and sys.stderr.isatty()
        self.shown = -1

    def update(self, done: int, failed: int, force: bool = False):
        if not self.enabled:
            return
        now = time.perf_counter()
        frac = done / self.total if self.total else 1.0
        if self.tty:
            if not force and now - self.last < 0.1 and done < self.total:
                return
        else:  # a log file: one line per tenth
            tenth = int(10 * frac)
            if tenth == self.shown:  # (forced updates too: no repeated lines)
                return
            self.shown = tenth
        self.last = now
        fill = int(round(self.width * frac))
        fail = f", {failed} failed" if failed else ""
        sys.stderr.write(f"{chr(13) if self.tty else ''}sweep [{'#' * fill}{'.' * (self.width - fill)}] "
                         f"{done}/{self.total} points{fail} {now - self.t0:6.1f} s"
                         + ("" if self.tty else "\n"))
        sys.stderr.flush()

    def close(self):
        if self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


def make_security(tls_ca=None, tls_cert=None, tls_key=None):
    """``dask.distributed.Security`` for a ``tls://`` scheduler from
    certificate files (PEM), or None when none are given. Missing files are
    reported at once, one line each."""
    files = {"tls_ca": tls_ca, "tls_cert": tls_cert, "tls_key": tls_key}
    if not any(files.values()):
        return None
    errors = [f"{k} = {v!r}: no such file" for k, v in files.items() if v and not os.path.isfile(v)]
    if not (tls_ca and tls_cert):
        errors.append("TLS needs at least --tls-ca and --tls-cert (and --tls-key unless the "
                      "certificate file holds the key)")
    if errors:
        raise ParameterError(errors)
    from dask.distributed import Security
    return Security(tls_ca_file=tls_ca, tls_client_cert=tls_cert, tls_client_key=tls_key,
                    require_encryption=True)


def _connect(scheduler, n_workers, security=None):
    """A Client, plus the LocalCluster we started (None for an existing one).

    ``scheduler`` may be ``tcp://`` or ``tls://`` (with ``security``, see
    :func:`make_security`). The default LocalCluster listens on 127.0.0.1
    only."""
    from dask.distributed import Client, LocalCluster
    if security is not None and not (scheduler or "").startswith("tls://"):
        raise ParameterError([f"scheduler = {scheduler!r}: TLS certificates need a tls:// address"])
    if (scheduler or "").startswith("tls://") and security is None:
        raise ParameterError([f"scheduler = {scheduler!r}: a tls:// address needs --tls-ca and --tls-cert"])
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s", security=security)
        except Exception as e:  # noqa: BLE001
            raise ParameterError([f"scheduler = {scheduler!r}: cannot connect: "
                                  f"{' '.join(str(e).split())}"]) from None
        try:
            client.wait_for_workers(1, timeout=60)
        except Exception:  # noqa: BLE001
            client.close()
            raise ParameterError([f"scheduler = {scheduler!r} has no workers"]) from None
        return client, None
    n = n_workers or os.cpu_count() or 2
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None,
                           scheduler_kwargs=LOCAL_SCHEDULER_KWARGS)
    return Client(cluster), cluster


def run_sweeps(config, output: str, scheduler: str | None = None, client=None,
               progress: bool = True, n_workers: int | None = None, on_result=None,
               security=None):
    """Run every sweep of ``config`` (a :class:`SweepConfig` or a path) and
    write ``output`` (netCDF4, one group per sweep); returns the results as
    an ``xarray.DataTree`` (root: global attributes and the run summary
    ``n_points``, ``n_done``, ``n_failed``, ``n_computed`` = points computed
    by this call; one child Dataset per sweep).

    The work runs on ``client`` if given, else on the dask scheduler at
    ``scheduler``, else on a LocalCluster of ``n_workers`` processes
    (default one per core) on 127.0.0.1. ``on_result(name, index, result)``
    is called on the client for every finished point."""
    cfg = load_config(config) if isinstance(config, (str, os.PathLike)) else config
    output = os.fspath(output)
    msg = check_writable(output)
    if msg:
        raise ParameterError([msg])
    sweeps, kept = {}, {}
    if os.path.exists(output):
        if not is_sweep_file(output):
            raise ParameterError([f"output = {output!r} exists and is not a meso_ddt sweep file: "
                                  f"remove it or choose another -o"])
        old = open_sweeps(output)
        kept = {k: v for k, v in old.items() if k != "/"}
    for spec in cfg.sweeps:
        ds = empty_dataset(spec, cfg.solver)
        if spec.name in kept:
            prev = kept.pop(spec.name)
            if prev.attrs.get("settings") != ds.attrs["settings"]:
                raise ParameterError([
                    f"output = {output!r}: sweep {spec.name!r} there was computed with other "
                    f"settings (baseline, solver or parameters): remove the file or choose another -o"])
            _merge_old(ds, prev, spec)
        sweeps[spec.name] = ds
    sweeps.update(kept)  # groups the config no longer names are kept as they are

    todo = [(spec, idx) for spec in cfg.sweeps
            for idx in itertools.product(*(range(n) for n in spec.shape))
            if not point_done(sweeps[spec.name], idx, cfg.retry_failed)]
    for spec, idx in todo:  # a retried failure starts clean
        for v in FLOAT_VARS:
            sweeps[spec.name][v].values[idx] = np.nan
        sweeps[spec.name]["error"].values[idx] = ""
    toml_text = _toml(cfg.resolved)
    n_total = sum(s.size for s in cfg.sweeps)
    state = {"computed": 0}

    def counts():
        done = failed = 0
        for spec in cfg.sweeps:
            ds = sweeps[spec.name]
            for idx in itertools.product(*(range(n) for n in spec.shape)):
                if point_done(ds, idx):
                    done += 1
                    failed += bool(str(ds["error"].values[idx]))
        return done, failed

    def root_attrs():
        done, failed = counts()
        a = global_attrs(cfg.title, toml_text)
        a.update(meso_ddt_kind=KIND, sweeps=" ".join(sweeps), n_points=n_total, n_done=done,
                 n_failed=failed, n_computed=state["computed"])
        return a

    done0, failed0 = counts()
    bar = _Bar(n_total, progress)
    bar.update(done0, failed0, force=True)
    own_client = own_cluster = None
    futures = []
    try:
        if todo:
            if client is None:
                own_client, own_cluster = _connect(scheduler, n_workers, security)
                client = own_client
            client.run(_warm_worker)
            token = uuid.uuid4().hex[:12]
            keys = {}
            for spec, idx in todo:
                key = f"meso_ddt-point-{spec.name}-{'-'.join(map(str, idx))}-{token}"
                fut = client.submit(compute_point, spec.point(idx), cfg.solver, key=key, pure=False)
                futures.append(fut)
                keys[fut.key] = (spec, idx)
            from dask.distributed import as_completed
            done, failed = done0, failed0
            last_write = time.perf_counter()
            for fut in as_completed(futures):
                spec, idx = keys[fut.key]
                res = fut.result()
                ds = sweeps[spec.name]
                for v in FLOAT_VARS:
                    ds[v].values[idx] = res[v]
                ds["error"].values[idx] = res["error"]
                state["computed"] += 1
                done += 1
                failed += bool(res["error"])
                fut.release()
                bar.update(done, failed)
                if on_result is not None:
                    on_result(spec.name, idx, res)
                now = time.perf_counter()
                if now - last_write >= cfg.checkpoint_interval:
                    _write(output, root_attrs(), sweeps)
                    last_write = time.perf_counter()
    finally:
        if futures and client is not None:
            try:
                client.cancel([f for f in futures if not f.done()])
            except Exception:  # noqa: BLE001
                pass
        _write(output, root_attrs(), sweeps)
        d, f = counts()
        bar.update(d, f, force=True)
        bar.close()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
    tree = xr.DataTree.from_dict({"/": xr.Dataset(attrs=root_attrs()),
                                  **{f"/{k}": v for k, v in sweeps.items()}})
    return tree


def _toml(doc: dict) -> str:
    import tomli_w
    return tomli_w.dumps(doc)


def sweep_main(config_path: str, output: str, scheduler: str | None = None,
               progress: bool = True, security=None):
    """Entry point of ``meso-ddt sweep CONFIG.toml [--scheduler ADDRESS] -o FILE.nc``.
    Returns the results (``xarray.DataTree``, see :func:`run_sweeps`);
    raises :class:`ParameterError` for bad input."""
    return run_sweeps(config_path, output, scheduler=scheduler, progress=progress, security=security)


def summary_table(tree_or_path) -> str:
    """A plain-text table of every point: sweep, parameters, threshold,
    bracket, D, phi_f, T_hat_peak, error."""
    sweeps = open_sweeps(tree_or_path) if isinstance(tree_or_path, (str, os.PathLike)) else \
        {k: v.to_dataset() for k, v in tree_or_path.children.items()}
    lines = [f"{'sweep':<8} {'point':<28} {'u_p_thr':>9} {'u_p_lo':>9} {'u_p_hi':>9} "
             f"{'D':>8} {'phi_f':>7} {'T_pk_ref':>8} {'T_pk_thr':>8}  error"]
    for name, ds in sweeps.items():
        if name == "/":
            continue
        dims = [d for d in ds["u_p_threshold"].dims]
        shape = ds["u_p_threshold"].shape
        for idx in itertools.product(*(range(n) for n in shape)):
            pt = ", ".join(f"{d}={_fmt_param(d, ds[d].values[i])}" for d, i in zip(dims, idx))
            v = {k: float(ds[k].values[idx]) for k in FLOAT_VARS}
            lines.append(f"{name:<8} {pt:<28} {v['u_p_threshold']:9.3f} {v['u_p_lo']:9.3f} "
                         f"{v['u_p_hi']:9.3f} {v['D']:8.2f} {v['phi_f']:7.4f} "
                         f"{v['T_hat_peak']:8.1f} {v['T_hat_peak_threshold']:8.1f}  "
                         f"{str(ds['error'].values[idx])}")
    return "\n".join(lines)


def _fmt_param(name, v):
    sp = param_spec(name)
    if sp is not None and sp.units == "m":
        return f"{v * 1e6:g}um"
    return f"{v:g}"


__all__ = ["SweepSpec", "SweepConfig", "parse_config", "load_config", "compute_point",
           "run_sweeps", "sweep_main", "make_security", "open_sweeps", "is_sweep_file", "summary_table",
           "FLOAT_VARS", "VAR_ATTRS"]
