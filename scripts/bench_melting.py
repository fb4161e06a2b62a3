"""Benchmark: the sphere kernel with melt = "latent" against "off"
(docs/melting.md).

The deposit history of the steady wave at ``--u-p`` (cumulative Eq. 5
dissipation and r_c along the particle path, inert) is replayed on one
sphere at fixed steps ``--h`` through the driver
(:func:`meso_ddt.sphere.driver.sphere_step`, and its melting twin), as the
transient solver's spheres take it; both runs do the same steps, so the
ratio is the cost of the melting kernel itself. Prints both times (best of
``--repeat``, interleaved), the ratio, and the peak centre temperatures.

    python scripts/bench_melting.py [--u-p 85.6] [--h 2e-9] [--N 100]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from meso_ddt import Params
from meso_ddt._numba import njit
from meso_ddt.sphere import layout as L
from meso_ddt.sphere import settings
from meso_ddt.sphere.driver import sphere_step, sphere_step_melt
from meso_ddt.sphere.linalg import factor_conduction
from meso_ddt.sphere.melt import melt_twin
from meso_ddt.sphere.stage import C_STAGE, GAMMA
from meso_ddt.steady import solve


@njit(cache=True)
def replay(T, lam, hist, h, grid, sp):
    """Steps of length ``h`` (s) with the deposits of ``hist`` (rows: E at
    t, t + GAMMA h, t + h (J/kg), sigma at the same times); returns the
    peak centre temperature (K), or -1 if a step failed."""
    N = T.shape[0]
    F = np.empty((3, N))
    factor_conduction(C_STAGE * h, grid, F)
    wk = np.empty((L.N_WORK, N))
    bufs = np.empty((L.N_BUF, N))
    res = np.zeros(L.N_RES)
    stp = np.zeros(L.N_STP)
    res[L.RES_PEAK] = -np.inf
    for n in range(hist.shape[1]):
        stp[L.STP_H] = h
        stp[L.STP_T0] = n * h
        stp[L.STP_DE1] = hist[1, n] - hist[0, n]
        stp[L.STP_DE] = hist[2, n] - hist[0, n]
        stp[L.STP_SIG0] = hist[3, n]
        stp[L.STP_SIG1] = hist[4, n]
        stp[L.STP_SIG2] = hist[5, n]
        if not sphere_step(T, lam, stp, grid, F, sp, wk, bufs, res):
            return -1.0
    return res[L.RES_PEAK]


replay_melt = melt_twin(replay, "replay_melt", sphere_step=sphere_step_melt)


def history(u_p, h, N):
    """Deposit history of the steady inert path at fixed steps h (rows of :func:`replay`)."""
    ds = solve(u_p, inert=True, N=N)
    t = ds["t_particle"].values
    E = ds["e_diss"].values
    sig = (ds["r_c"].values / float(ds.attrs["r_o"])) ** 3
    t0 = np.arange(0.0, t[-1] - h, h)
    rows = []
    for tt in (t0, t0 + GAMMA * h, t0 + h):
        rows.append(np.interp(tt, t, E))
    for tt in (t0, t0 + GAMMA * h, t0 + h):
        rows.append(np.interp(tt, t, sig))
    return np.array(rows), float(ds.attrs["r_o"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--u-p", type=float, default=85.6)
    ap.add_argument("--h", type=float, default=2e-9)
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    from meso_ddt.sphere import make_grid
    hist, r_o = history(a.u_p, a.h, a.N)
    runs = {}
    for melt, kernel in (("off", replay), ("latent", replay_melt)):
        p = Params(melt=melt)
        g = make_grid(a.N, r_o, p.alpha).g
        sp = settings(p, inert=True, max_level=20, melt_ok=True)
        kernel(np.full(a.N, p.T0), np.zeros(a.N), hist, a.h, g, sp)    # compile (or load) it
        runs[melt] = (kernel, g, sp, p.T0)
    out = {m: (np.inf, 0.0) for m in runs}
    for _ in range(a.repeat):                  # interleaved, so that both see the same load
        for melt, (kernel, g, sp, T0) in runs.items():
            T = np.full(a.N, T0)
            lam = np.zeros(a.N)
            t = time.perf_counter()
            peak = kernel(T, lam, hist, a.h, g, sp)
            out[melt] = (min(out[melt][0], time.perf_counter() - t), peak)
    for melt, (best, peak) in out.items():
        print(f"melt = {melt:7s} {hist.shape[1]} steps of {a.h:g} s: {best * 1e3:8.2f} ms, "
              f"peak centre T_hat {peak:.2f} K")
    print(f"ratio latent / off: {out['latent'][0] / out['off'][0]:.3f}")


if __name__ == "__main__":
    main()
