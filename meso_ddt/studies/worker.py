"""The work of one sweep point, run on a Dask worker: never raises, a
failure is data."""
from __future__ import annotations

import math
import os
import time

from .._numba import CompileTimer
from ..output import result
from ..params import DEFAULT
from .config import STEADY_SOLVER_DEFAULTS
from .store import FLOAT_VARS


def compute_point(changes: dict, solver: dict) -> dict:
    """Threshold and summary figures for the baseline changed by ``changes``.
    Never raises: a failure is returned as ``error`` with the numbers it
    did not reach left NaN."""
    out = {v: math.nan for v in FLOAT_VARS}
    out["error"] = ""
    try:
        from ..steady import end_state, solve, threshold
        p = DEFAULT.replace(**changes)
        opts = {k: v for k, v in solver.items() if k not in STEADY_SOLVER_DEFAULTS}
        N = solver["N"]
        u_ref = solver.get("u_p_ref")
        if u_ref:
            ds = solve(u_ref, p, inert=True, N=N, record=False, **opts)
            out["T_hat_peak"] = float(result(ds, "T_hat_peak"))
        r = threshold(p, N=N, tol=solver["tol"], lo=solver["lo"], hi=solver["hi"], **opts)
        out.update(u_p_threshold=float(r.u_p_threshold), u_p_lo=float(r.u_p_lo),
                   u_p_hi=float(r.u_p_hi), n_solves=float(r.n_solves))
        es = end_state(r.u_p_threshold, p)
        out.update(D=float(es.D), phi_f=float(es.phi_f), P_s_f=float(es.P_s_f))
        ds = solve(r.u_p_threshold, p, inert=True, N=N, record=False, **opts)
        out["T_hat_peak_threshold"] = float(result(ds, "T_hat_peak"))
    except Exception as e:  # noqa: BLE001 - a failed point is data, not a crash
        msg = " ".join(str(e).split()) or repr(e)
        out["error"] = f"{type(e).__name__}: {msg}"
    return out


def warm_worker() -> int:
    """Import and JIT-load the steady kernels once per worker process."""
    from ..steady import solve, threshold
    threshold(DEFAULT, N=8, tol=50.0)
    solve(85.6, DEFAULT, inert=True, N=8, record=False)
    return os.getpid()


def compute_tube_point(base: dict, changes: dict, solver: dict) -> dict:
    """One point of a transient sweep (see :mod:`meso_ddt.studies.tubeconfig`):
    the run's ignition record, or with ``solver["threshold"]`` the tube
    threshold (serial bisection). Single-threaded; never raises."""
    import copy

    from ..transient.config import config_from_dict
    from ..transient.threshold import run_record, threshold
    from .cluster import single_thread
    from .store import TUBE_THRESHOLD_VARS, TUBE_VARS
    from .tubeconfig import set_key
    out = {v: math.nan for v in TUBE_VARS + TUBE_THRESHOLD_VARS}
    out.update(error="", ignition_zone="")
    t0 = time.perf_counter()
    timer = CompileTimer().__enter__()
    try:
        single_thread()
        data = copy.deepcopy(base)
        for k, v in changes.items():
            set_key(data, k, v)
        cfg = config_from_dict(data)
        data = cfg.data
        x_min = cfg.x_face if solver.get("x_min") is None else solver["x_min"]
        if solver.get("threshold"):
            from .tube import default_bracket
            lo, hi = default_bracket(cfg, solver.get("lo"), solver.get("hi"))
            r = threshold(data, lo, hi, tol=solver["tol"], x_face=x_min)
            out.update(u_p_threshold=r.u_p_threshold, u_p_lo=r.u_p_lo, u_p_hi=r.u_p_hi, n_runs=float(r.n_runs))
        else:
            rec = run_record(data, cfg.u_p, x_min).encode()
            out.update({k: rec[k] for k in rec if k in out})
            out["ignited"] = float(rec["ignited"])
    except Exception as e:  # noqa: BLE001 - a failed point is data, not a crash
        msg = " ".join(str(e).split()) or repr(e)
        out["error"] = f"{type(e).__name__}: {msg}"
    finally:
        timer.__exit__(None, None, None)
    out["wall_time"] = time.perf_counter() - t0
    out["compile_time"] = timer.seconds
    return out


def compute(kind: str, base, changes: dict, solver: dict) -> dict:
    """The work of one point of a sweep of ``kind``."""
    if kind == "transient":
        return compute_tube_point(base, changes, solver)
    return compute_point(changes, solver)
