"""Ignition threshold piston speed by bisection (docs/model.md, section 6)."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .._numba import CompileTimer
from ..bisection import bisect
from ..output import global_attrs, scalar_vars
from ..params import DEFAULT, Params, ParameterError
from ..tomlio import params_toml
from .problem import max_speed
from .solver import ignites

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr


@dataclass
class ThresholdResult:
    """Bracket of the ignition threshold: ``u_p_lo`` does not ignite,
    ``u_p_hi`` does; ``u_p_threshold`` is their midpoint (m/s)."""

    u_p_threshold: float
    u_p_lo: float
    u_p_hi: float
    tol: float
    n_solves: int
    params: Params = field(repr=False)
    N: int = 100
    method: str = "numba"
    wall_time: float = field(default=float("nan"), compare=False)     # s, the whole bisection
    compile_time: float = field(default=float("nan"), compare=False)  # s of it compiling Numba kernels

    def to_dataset(self) -> xr.Dataset:
        """The threshold file: 0-d variables ``u_p_threshold``, ``u_p_lo``,
        ``u_p_hi`` (m s-1) and the end state at the threshold ``D``
        (m s-1), ``phi_f``, ``P_s_f`` (Pa), as a sweep point's (the
        results); the settings ``tol``, ``N``, ``method``, ``solid`` and the
        record ``n_solves`` as attributes."""
        import xarray as xr
        from .endstate import end_state
        es = end_state(self.u_p_threshold, self.params)
        results = dict(u_p_threshold=self.u_p_threshold, u_p_lo=self.u_p_lo, u_p_hi=self.u_p_hi,
                       D=es.D, phi_f=es.phi_f, P_s_f=es.P_s_f)
        ds = xr.Dataset(scalar_vars(results, "sweep"))       # a threshold file is one sweep point
        ds.attrs = global_attrs("meso_ddt steady ignition threshold", params_toml(self.params))
        ds.attrs.update(tol=self.tol, n_solves=self.n_solves, N=self.N, method=self.method,
                        solid=self.params.solid, wall_time=self.wall_time, compile_time=self.compile_time)
        return ds


def threshold(params: Params | None = None, N: int = 100, tol: float = 0.01,
              lo: float = 1.0, hi: float = 1000.0, method: str = "numba",
              **opts) -> ThresholdResult:
    """Lowest piston speed (m/s) whose steady wave ignites, by bisection
    until ``u_p_hi - u_p_lo <= tol`` (m/s). ``hi`` is doubled (up to
    64x) if it does not ignite; ``lo`` must not ignite. With a
    compressible solid the bracket stays below the highest admissible
    speed (:func:`~meso_ddt.steady.problem.max_speed`, D < 0.95 c_s0), so
    a dense bed never fails for that reason. A solver failure raises (it
    is never read as 'no ignition'). ``wall_time`` and ``compile_time``
    (s) of the result: the whole call and the Numba compiling in it."""
    t0 = time.perf_counter()
    with CompileTimer() as ct:
        r = _threshold(params, N, tol, lo, hi, method, **opts)
    r.wall_time = time.perf_counter() - t0
    r.compile_time = ct.seconds
    return r


def _threshold(params, N, tol, lo, hi, method, **opts) -> ThresholdResult:
    params = DEFAULT if params is None else params
    if not (tol > 0):
        raise ParameterError([f"tol = {tol!r} is out of range: must be > 0 m/s"])
    if not (0 < lo < hi):
        raise ParameterError([f"bracket lo = {lo!r}, hi = {hi!r} is not allowed: need 0 < lo < hi"])
    n = 0

    def test(u):
        nonlocal n
        n += 1
        return ignites(u, params, N=N, method=method, **opts)

    u_max = max_speed(params) * (1.0 - 1e-9)
    if lo >= u_max:
        raise ParameterError([f"lo = {lo!r} m/s is out of range: the steady wave needs u_p < {u_max:.2f} m/s "
                              f"(D < 0.95 c_s0, {params.solid} solid)"])
    if test(lo):
        raise ParameterError([f"lo = {lo!r} m/s already ignites: give a lower bracket"])
    hi = min(hi, u_max)
    for _ in range(7):
        if test(hi):
            break
        if hi >= u_max:
            raise ParameterError([f"no ignition up to u_p = {hi:.2f} m/s, the highest speed the steady "
                                  f"wave admits (D < 0.95 c_s0, {params.solid} solid)"])
        lo, hi = hi, min(2.0 * hi, u_max)
    else:
        raise ParameterError([f"no ignition up to u_p = {hi:g} m/s: give a higher bracket"])
    lo, hi = bisect(test, lo, hi, tol)
    return ThresholdResult(0.5 * (lo + hi), lo, hi, tol, n, params, N, method)
