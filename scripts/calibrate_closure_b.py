#!/usr/bin/env python
"""Calibrate closure B (meso_ddt.closures.b) as its module docstring says,
compare the constants with b.py's defaults, and print the paper's targets
reached by closures A and B side by side.

Anchors (paper Section 4; docs/closures.md; u_p = 85.6 m/s, R = 25 um,
incompressible solid, N = 100 radial cells):

1. ``K_beta``: the compacted end state ``beta_eq(phi_f) = P_s`` with
   ``phi_f = 0.9196``, ``P_s = 34.52 MPa``.
2. ``psi_star``: the recoverable energy there equals closure A's,
   ``B(phi_f, f(phi_f)) = B_f`` (Eq. 6; closure A gives 127.88 J/kg).
3. ``a_crush``: the peak heating rate of the localization centre on the
   inert steady path, ``S_hat = 0.52 GW/cm3`` (0.52e15 W m-3).

Steps 1-2 are closed form for a given ``a``: on the equilibrium branch
``y = psi_eq/psi_star = g(x)`` does not depend on ``psi_star``, so
``beta_eq = rho_s phi B'(psi_eq)`` is proportional to ``K`` and independent
of ``psi_star``, and ``B = (K psi_star/rho_s0)(-ln(1 - y) - y)`` is
proportional to ``K psi_star``. One evaluation of the package's
``beta_eq`` and ``B`` (:class:`meso_ddt.model.Model`) at trial values
therefore gives the exact constants by rescaling (the script checks the
residuals). Step 3 is Newton on ``a`` with a central-difference
derivative of the steady solver's ``S_hat_peak``.

    PYTHONPATH=. python scripts/calibrate_closure_b.py [--tol 1e-6]
"""
import argparse
import time

import _figcommon  # noqa: F401  (puts the repository on sys.path)

from meso_ddt import plugins
from meso_ddt.model import Model
from meso_ddt.output import result
from meso_ddt.params import Params
from meso_ddt.steady import end_state, ignites, solve, threshold

U_P = 85.6                 # m/s, the paper's reference piston speed
PHI_F = 0.9196             # compacted solid volume fraction (paper 0.92; docs/verification.md)
P_S_F = 34.52e6            # Pa, compacted solid pressure (paper 34.5 MPa; docs/verification.md)
S_HAT = 0.52e15            # W m-3, paper's peak centre heating rate 0.52 GW/cm3
N = 100                    # radial cells (docs/verification.md)
GW_CM3 = 1e-15             # W m-3 -> GW cm-3
BASE = dict(R=25e-6, solid="incompressible")


def recoverable_energy(model: Model, phi: float) -> float:
    """B(phi, f(phi)) (J/kg): Eq. 6's recoverable energy on the equilibrium branch."""
    return model.B(phi, model.f(phi))


def closed_form(a: float, B_f: float) -> Params:
    """Closure B with shape ``a`` and K, psi_star from anchors 1-2 (exact by
    the proportionalities of the module docstring)."""
    trial = Params(closure="B", a_crush=a, **BASE)
    K = trial.K_beta * P_S_F / Model(trial).beta_eq(PHI_F)
    trial = trial.replace(K_beta=K)
    ps = trial.psi_star * B_f / recoverable_energy(Model(trial), PHI_F)
    return trial.replace(psi_star=ps)


def s_hat_peak(p: Params) -> float:
    """Peak centre heating rate S_hat (W m-3) of the inert steady path at U_P."""
    return float(result(solve(U_P, p, inert=True, N=N, record=False), "S_hat_peak"))


def newton(a0: float, B_f: float, tol: float, da: float = 1e-2, maxit: int = 20):
    """Newton on a for S_hat_peak(a) = S_HAT (relative tolerance ``tol``)."""
    a = a0
    for it in range(maxit):
        p = closed_form(a, B_f)
        s = s_hat_peak(p)
        slope = (s_hat_peak(closed_form(a + da, B_f)) - s_hat_peak(closed_form(a - da, B_f))) / (2 * da)
        print(f"  Newton {it}: a = {a:.6f}  S_hat_peak = {s * GW_CM3:.6f} GW/cm3  "
              f"dS/da = {slope * GW_CM3:.5f} GW/cm3")
        if abs(s - S_HAT) <= tol * S_HAT:
            return a, p, slope
        a -= (s - S_HAT) / slope
    raise RuntimeError(f"Newton on a did not converge in {maxit} iterations (a = {a})")


def targets(p: Params) -> dict:
    """The paper's Section 4 numbers reached with Params ``p``."""
    es = end_state(U_P, p)
    ds = solve(U_P, p, inert=True, N=N, record=False)
    r = threshold(p, N=N)                      # bracket 1..1000 m/s, tol 0.01 m/s (docs/model.md)
    return {
        "D": es.D, "phi_f": es.phi_f, "P_s": es.P_s_f,
        "B_f": recoverable_energy(Model(p), es.phi_f),
        "S_hat": result(ds, "S_hat_peak"), "phi_S": result(ds, "phi_at_S_hat_peak"),
        "T_hat": result(ds, "T_hat_peak"), "thr": r.u_p_threshold, "thr_lo": r.u_p_lo, "thr_hi": r.u_p_hi,
        "ig856": ignites(85.6, p, N=N), "ig857": ignites(85.7, p, N=N),
    }


ROWS = [  # key, label, paper, format
    ("D", "D (m/s)", "297.5", "{:.2f}"),
    ("phi_f", "phi_f", "0.92", "{:.5f}"),
    ("P_s", "P_s (MPa)", "34.5", lambda v: f"{v * 1e-6:.3f}"),
    ("B_f", "B_f, recoverable energy (J/kg)", "-", "{:.2f}"),
    ("S_hat", "peak S_hat (GW/cm3)", "0.52", lambda v: f"{v * GW_CM3:.4f}"),
    ("phi_S", "phi at peak S_hat", "0.73", "{:.4f}"),
    ("T_hat", "inert peak centre T_hat (K)", "735.5", "{:.2f}"),
    ("thr", "ignition threshold (m/s)", "85.6-85.7", "{:.3f}"),
    ("bracket", "  bisection bracket (m/s)", "", None),
    ("ig", "  ignites at 85.6 / 85.7", "no / yes", None),
]


def cell(key, fmt, t):
    if key == "bracket":
        return f"{t['thr_lo']:.3f}-{t['thr_hi']:.3f}"
    if key == "ig":
        return f"{'yes' if t['ig856'] else 'no'} / {'yes' if t['ig857'] else 'no'}"
    return fmt(t[key]) if callable(fmt) else fmt.format(t[key])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tol", type=float, default=1e-6, help="relative tolerance on S_hat (default 1e-6)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    defaults = Params(closure="B", **BASE)
    spec = plugins.get("closure", "B").parameters
    model_A = Model(Params(**BASE))
    B_f = recoverable_energy(model_A, PHI_F)
    print(f"closure A: B(phi_f, f(phi_f)) at phi_f = {PHI_F} is B_f = {B_f:.4f} J/kg")
    print(f"Newton on a_crush for peak S_hat = {S_HAT * GW_CM3:.2f} GW/cm3 "
          f"(from b.py's a_crush = {spec['a_crush'].default}):")
    a_fit, p_fit, slope = newton(defaults.a_crush, B_f, a.tol)
    m = Model(p_fit)
    print(f"  residuals: beta_eq(phi_f) - P_s = {m.beta_eq(PHI_F) - P_S_F:.3g} Pa, "
          f"B_f(B) - B_f(A) = {recoverable_energy(m, PHI_F) - B_f:.3g} J/kg")

    print("\nconstants        calibrated     b.py default   agree to the digits shown?")
    mismatch = []
    for name, digits in (("a_crush", 4), ("psi_star", 6), ("K_beta", -3)):
        fit, dflt = getattr(p_fit, name), spec[name].default
        same = round(fit, digits) == round(dflt, digits)
        if not same:
            mismatch.append(name)
        print(f"  {name:<10} {fit:14.6g} {dflt:14.6g}   {'yes' if same else 'NO'}")
    s_default = s_hat_peak(defaults)
    print(f"  b.py's defaults give peak S_hat = {s_default * GW_CM3:.5f} GW/cm3 "
          f"({(s_default / S_HAT - 1) * 100:+.3f} % from 0.52); dS/da = {slope * GW_CM3:.4f} GW/cm3, "
          f"so the paper's two digits (0.52 +- 0.005) fix a only to +-{0.005e15 / slope:.2f}")
    if mismatch:
        print(f"  NOTE: {', '.join(mismatch)} differ from b.py's defaults (b.py is not changed)")

    cols = [("A", Params(**BASE)), ("B (b.py defaults)", defaults)]
    if mismatch:
        cols.append(("B (calibrated here)", p_fit))
    res = [targets(p) for _, p in cols]
    print(f"\nTargets at u_p = {U_P} m/s, R = 25 um, incompressible, N = {N}:\n")
    head = "| quantity | paper | " + " | ".join(c for c, _ in cols) + " |"
    print(head)
    print("|" + "---|" * (2 + len(cols)))
    for key, label, paper, fmt in ROWS:
        print(f"| {label} | {paper} | " + " | ".join(cell(key, fmt, t) for t in res) + " |")
    print(f"\n({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
