"""The work of one sweep point, run on a Dask worker: never raises, a
failure is data."""
from __future__ import annotations

import math
import os

from ..params import DEFAULT
from .config import SOLVER_DEFAULTS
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


def warm_worker() -> int:
    """Import and JIT-load the steady kernels once per worker process."""
    from ..steady import solve, threshold
    threshold(DEFAULT, N=8, tol=50.0)
    solve(85.6, DEFAULT, inert=True, N=8, record=False)
    return os.getpid()
