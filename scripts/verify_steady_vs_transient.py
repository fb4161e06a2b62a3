#!/usr/bin/env python
"""Transient vs steady (docs/verification.md): the reference case
(runs/hmx_piston_85p6.toml: 85.6 m/s, 20 mm, dx = 10 um, N = 100, reactive,
front to 15 mm) with the steady-history drive and with the default ramp,
against the steady solver (Murnaghan EOS, same parameters and N).

The transient snapshot at the end (every cell, aligned at the mid-level of
phi, xi = x - x_front) is overlaid on the steady profile (aligned the same
way): phi, u, P_s, r_c, S_hat, bulk T and the centre T_hat; the script
prints the largest differences over the wave (4 mm behind to 1.5 mm ahead
of the front) and the cells' peak centre T_hat.

    python scripts/verify_steady_vs_transient.py [-o verify.png] [--dx 1e-5] [--inert] [--clear-cache]
"""
import argparse
import os
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", "--output", default="verify_steady_vs_transient.png")
    ap.add_argument("--dx", type=float, default=None)
    ap.add_argument("--up", type=float, default=85.6)
    ap.add_argument("--inert", action="store_true")
    ap.add_argument("--clear-cache", action="store_true", help="compile afresh (MESO_DDT_NUMBA_CACHE=0)")
    a = ap.parse_args()
    if a.clear_cache:
        os.environ["MESO_DDT_NUMBA_CACHE"] = "0"
    from scipy.interpolate import interp1d

    from meso_ddt.output import result
    from meso_ddt.steady import solve
    from meso_ddt.transient import TubeRun, load_config
    from meso_ddt.transient.spheres import CELL_TPEAK

    ref = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "hmx_piston_85p6.toml")
    base = [f"piston.u_p={a.up}", "spheres.stop=never", "output.frame_every=1.0"]
    if a.dx:
        base.append(f"grid.dx={a.dx}")
    if a.inert:
        base.append("spheres.inert=true")
    cfg0 = load_config(ref, base)
    P = cfg0.params
    N = cfg0.spheres.N
    st = solve(a.up, params=P, inert=a.inert, N=N)
    phi_mid = 0.5 * (P.phi0 + result(st, "phi_f"))
    xi, phi = st.xi.values, st.phi.values
    i = np.flatnonzero(phi >= phi_mid)[0]
    xi_mid = xi[i - 1] + (phi_mid - phi[i - 1]) / (phi[i] - phi[i - 1]) * (xi[i] - xi[i - 1])
    sx = xi - xi_mid                                    # 0 at the mid-level, < 0 behind
    steady = {"phi": st.phi.values, "u": st.u.values, "P_s": st.P_s.values, "r_c": st.r_c.values,
              "S_hat": st.S_hat.values, "T": st["T"].values, "T_hat_centre": st.T_hat_centre.values}
    print(f"steady ({P.solid}, N = {N}): D = {result(st, 'D'):.3f} m/s, peak centre T_hat = "
          f"{result(st, 'T_hat_peak'):.2f} K, final r_c = {st.r_c.values[-1] * 1e6:.4f} um, ignited = {result(st, 'ignited')}")
    runs = {}
    for drive in ("steady-history", "default"):
        sets = list(base) + (["piston.drive=steady-history"] if drive == "steady-history" else [])
        t0 = time.perf_counter()
        r = TubeRun(load_config(ref, sets), keep_frames=True)
        ds = r.run()
        s, b = r.summary, r
        f = ds.isel(t_frame=-1)
        xt = f["x"].values - float(f["x_front"])
        runs[drive] = (xt, f, s, b)
        print(f"transient, {drive} drive ({cfg0.drive if drive == 'default' else drive}"
              f"{', t_ramp = %g us' % (cfg0.t_ramp * 1e6) if drive == 'default' else ''}): "
              f"{time.perf_counter() - t0:.1f} s, D = {s['D_measured']:.3f} m/s, front {s['x_front'] * 1e3:.2f} mm, "
              f"first ignition: {s['first_ignition_zone']}")
    names = ["phi", "u", "P_s", "r_c", "S_hat", "T", "T_hat_centre"]
    units = {"phi": ("", 1), "u": ("m/s", 1), "P_s": ("MPa", 1e-6), "r_c": ("um", 1e6),
             "S_hat": ("GW/cm3", 1e-15), "T": ("K", 1), "T_hat_centre": ("K", 1)}
    print("\nmax |transient - steady| over the wave (xi from -4 to +1.5 mm of the front):")
    print(f"{'':16s}" + "".join(f"{n:>14s}" for n in names))
    for drive, (xt, f, s, b) in runs.items():
        sel = (xt > -4e-3) & (xt < 1.5e-3) & (xt > sx.min()) & (xt < sx.max())
        row = []
        for n in names:
            ip = interp1d(sx, steady[n])
            d = np.max(np.abs(f[n].values[sel] - ip(xt[sel])))
            row.append(d * units[n][1])
        print(f"{drive:16s}" + "".join(f"{v:14.4g}" for v in row))
    print("(units: " + ", ".join(f"{n} {u[0]}" for n, u in units.items() if u[0]) + ")")
    for drive, (xt, f, s, b) in runs.items():
        x0 = (np.arange(b.bulk.n) + 0.5) * (cfg0.length / cfg0.n_cells)
        done = (x0 > 1e-3) & (b.bulk.x < s["x_front"] - 1e-3)
        pk = b.spheres.cells[done, CELL_TPEAK]
        print(f"{drive}: peak centre T_hat of the cells > 1 mm from the piston behind the peak: "
              f"{pk.min():.2f} .. {pk.max():.2f} K (steady {result(st, 'T_hat_peak'):.2f} K)")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 4, figsize=(15, 6.5))
    ax = ax.ravel()
    for k, n in enumerate(names):
        sc = units[n][1]
        ax[k].plot(sx * 1e3, steady[n] * sc, "k-", lw=2.5, alpha=0.5, label="steady solver")
        for drive, (xt, f, s, b) in runs.items():
            ax[k].plot(xt * 1e3, f[n].values * sc, "-", lw=1, label=f"transient, {drive}")
        ax[k].set_xlim(-8, 3)
        ax[k].set_xlabel(r"$\xi$ = x - x$_{front}$ (mm)")
        ax[k].set_ylabel(f"{n} ({units[n][0]})" if units[n][0] else n)
    ax[0].legend(fontsize="x-small")
    ax[-1].set_axis_off()
    fig.suptitle(f"transient vs steady, u_p = {a.up} m/s, dx = {cfg0.dx * 1e6:g} um, N = {N}"
                 + (", inert" if a.inert else ", reactive"))
    fig.tight_layout()
    fig.savefig(a.output, dpi=120)
    print(f"written {a.output}")


if __name__ == "__main__":
    main()
