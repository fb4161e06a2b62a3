"""``meso-ddt`` command line (DESIGN 6).

Subcommands: ``steady``, ``threshold``, ``run``, ``validate``, ``sweep``, ``plot``.
Units at this edge: speeds in m/s, lengths in the file are SI. Bad input
gives one line naming the parameter, the value and the allowed range, exit
code 2, and no traceback.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from .output import OutputError, scalars
from .params import DEFAULT, ParameterError, check_value, parse_assignment

EXIT_USAGE = 2
EXIT_FAILURE = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message):                   # one line, exit 2
        raise ParameterError([f"{self.prog}: {message}"])


def _params(sets, solid=None):
    changes = {}
    errors = []
    for s in sets or []:
        try:
            name, value = parse_assignment(s)
            changes[name] = value
            msg = check_value(name, value)
            if msg:
                errors.append(msg)
        except ParameterError as e:
            errors += e.errors
    if solid:
        changes["solid"] = solid
    if errors:
        raise ParameterError(errors)
    return DEFAULT.replace(**changes)


def _check_output(path):
    from .output import check_writable
    msg = check_writable(path)
    if msg:
        raise ParameterError([msg])


def _speed(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"u_p = {text!r} is not a number: must be > 0 m/s")
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"u_p = {text!r} is out of range: must be > 0 m/s (finite)")
    return v


def _solver_options(items) -> dict:
    """``--solver NAME=VALUE`` options of the steady solver (the names of
    a sweep's [solver] table: T_cut, t_obs, rtol, ...); checked by the
    solver, every problem at once."""
    from . import tomlio
    out, errors = {}, []
    for text in items or ():
        name, sep, raw = text.partition("=")
        if not sep or not name.strip():
            errors.append(f"--solver {text!r} is not of the form NAME=VALUE")
            continue
        out[name.strip()] = tomlio.value(raw.strip())
    if errors:
        raise ParameterError(errors)
    return out


def cmd_steady(a):
    from .output import write_netcdf
    from .steady import solve
    params = _params(a.set, a.solid)
    if a.output:
        _check_output(a.output)
    from ._numba import CompileTimer
    t0 = time.perf_counter()
    with CompileTimer() as ct:
        ds = solve(a.up, params, inert=a.inert, N=a.N, method=a.method, **_solver_options(a.solver))
    wall = time.perf_counter() - t0
    at = scalars(ds)
    lines = [
        f"steady compaction wave: u_p = {at['u_p']:.4g} m/s, solid {at['solid']}, "
        f"{'inert' if a.inert else 'reactive'}, N = {at['N']}, method {at['method']}",
        f"  wave speed D          {at['D']:.3f} m/s",
        f"  end state             phi_f = {at['phi_f']:.5f}, P_s = {at['P_s_f'] / 1e6:.3f} MPa",
        f"  bulk T, end of path   {float(ds['T'][-1]):.2f} K",
        f"  r_c start -> end      {at['r_c0'] * 1e6:.3f} -> {float(ds.r_c[-1]) * 1e6:.3f} um",
        f"  peak S_hat            {at['S_hat_peak'] / 1e15:.3f} GW/cm^3 at phi = {at['phi_at_S_hat_peak']:.3f}",
        f"  peak centre T_hat     {at['T_hat_peak']:.2f} K at xi = {at['xi_peak'] * 1e3:.3f} mm",
    ]
    if not a.inert:
        if at["ignited"]:
            lines.append(f"  IGNITED               {at['message']}; "
                         f"t = {at['t_ignition'] * 1e6:.3f} us after compaction starts"
                         + (f" (the front, phi's mid-level, passes at {at['t_front'] * 1e6:.3f} us)"
                            if math.isfinite(at['t_front']) else " (before the front, phi's mid-level, passes)")
                         + f", xi = {at['xi_ignition'] * 1e3:.3f} mm")
        else:
            lines.append(f"  not ignited           ({at['message']})")
    lines.append(f"  wall time             {wall:.3f} s (compile {ct.seconds:.3f} s of it)")
    if a.output:
        write_netcdf(ds, a.output)
        lines.append(f"  written               {a.output}")
    print("\n".join(lines))
    return 0


def cmd_threshold(a):
    from .output import write_netcdf
    from .steady import threshold
    params = _params(a.set, a.solid)
    if a.output:
        _check_output(a.output)
    r = threshold(params, N=a.N, tol=a.tol, lo=a.lo, hi=a.hi, method=a.method, **_solver_options(a.solver))
    print(f"ignition threshold: u_p = {r.u_p_threshold:.3f} m/s "
          f"(no ignition at {r.u_p_lo:.4f}, ignition at {r.u_p_hi:.4f}; "
          f"{r.n_solves} solves, {r.wall_time:.2f} s, compile {r.compile_time:.2f} s of it; "
          f"solid {params.solid}, N = {a.N})")
    if a.output:
        write_netcdf(r.to_dataset(), a.output)
        print(f"written {a.output}")
    return 0


def cmd_validate(a):
    """A run configuration, or a sweep configuration (one with [[sweep]]
    tables), checked whole."""
    from . import tomlio
    doc, _ = tomlio.read(a.config)
    if "sweep" in doc:
        from .studies import load_config as load_sweep
        if a.set:
            raise ParameterError(["--set applies to run configurations; edit the sweep file instead"])
        cfg = load_sweep(a.config)
        kind = "transient tube runs" if cfg.kind == "transient" else "steady ignition thresholds"
        print(f"{a.config}: valid sweep of {kind} ({cfg.n_points} points in {len(cfg.sweeps)} sweeps: "
              f"{', '.join(s.name for s in cfg.sweeps)})")
        return 0
    from .transient import load_config
    cfg = load_config(a.config, a.set or [])
    print(f"{a.config}: valid ({cfg.n_cells} cells, u_p = {cfg.u_p:g} m/s, drive {cfg.drive}, "
          f"solid {cfg.params.solid}, closure {cfg.params.closure})")
    return 0


def cmd_run(a):
    from .transient import load_config, run_from_toml
    if a.output:
        _check_output(a.output)
    cfg = load_config(a.config, a.set or [])
    p = cfg.params
    summary = run_from_toml(cfg, (), a.output, progress=not a.quiet, restart=a.restart)
    print(f"model: {p.solid} solid, closure {p.closure} (steady values below are for this pair)")
    print(transient_summary(summary))
    return 0


def cmd_sweep(a):
    from .studies import make_security, run_sweeps, summary_table
    _check_output(a.output)
    security = make_security(a.tls_ca, a.tls_cert, a.tls_key)
    t0 = time.perf_counter()
    tree = run_sweeps(a.config, a.output, a.scheduler, progress=not a.quiet, security=security)
    print(summary_table(tree))
    at = tree.attrs
    print(f"{at.get('n_done', '?')} of {at.get('n_points', '?')} points done "
          f"({at.get('n_computed', '?')} computed now, {at.get('n_failed', 0)} failed), "
          f"{time.perf_counter() - t0:.1f} s; written {a.output}")
    return 0


def cmd_tube_threshold(a):
    from .studies import make_security
    from .studies.tube import summary_text, tube_threshold
    _check_output(a.output)
    if a.workers is not None and a.scheduler:
        raise ParameterError(["--workers and --scheduler exclude each other: the scheduler's "
                              "workers are used"])
    from .transient import load_config
    security = make_security(a.tls_ca, a.tls_cert, a.tls_key)
    cfg = load_config(a.config, a.set or [])
    ds = tube_threshold(cfg, lo=a.lo, hi=a.hi, tol=a.tol, x_min=a.x_min, workers=a.workers,
                        scheduler=a.scheduler, output=a.output, progress=not a.quiet, security=security)
    print(f"model: {cfg.params.solid} solid, closure {cfg.params.closure}")
    print(summary_text(ds))
    print(f"written {a.output}")
    return 0


def cmd_plot(a):
    from .plotting import plot_file
    out = plot_file(a.file, a.output)
    print(f"written {out}")
    return 0


def transient_summary(s: dict) -> str:
    """The summary of a tube run (``meso-ddt run``), SI values shown in us and mm.
    A run that stopped before its wave formed (``wave_formed`` 0) prints no
    wave speed; it gives the local wave speed at the igniting cell instead.
    The bulk scheme describes its own statistics."""
    from .transient.schemes import scheme_class
    lines = []
    if "ignited" in s and "sphere_N" in s:
        lines += _ignition_lines(s)
    if s.get("wave_formed", 1):
        lines.append(f"wave speed D = {s['D_measured']:.4f} m/s (steady {s['D_steady']:.4f}, "
                     f"rel. diff {s['D_rel_error']:+.2e})")
    else:
        text = (f"the wave had not formed when the run stopped (no wave speed measured; "
                f"steady D {s['D_steady']:.4f} m/s)")
        pre = ("ignition" if s.get("ignition_zone", "none") != "none" else
               "first_ignition" if s.get("first_ignition_zone", "none") != "none" else None)
        if pre is not None:
            ratio = s["D_local_over_D_steady" if pre == "ignition" else "first_ignition_D_local_over_D_steady"]
            text += (f"; at the igniting cell {s[f'{pre}_cell']}: local wave speed "
                     f"{s[f'{pre}_D_local']:.1f} m/s ({_LEVEL.get(s.get(f'{pre}_D_local_level'), '')}"
                     f"D/D_steady = {ratio:.4f})")
        lines.append(text)
    if np.isfinite(s["phi_f"]):
        lines.append(f"end state phi_f = {s['phi_f']:.6f} (steady {s['phi_f_steady']:.6f}), "
                     f"P_s = {s['P_s_f'] / 1e6:.4f} MPa (steady {s['P_s_f_steady'] / 1e6:.4f})")
    else:
        lines.append(f"no compacted end state behind the front yet (steady phi_f {s['phi_f_steady']:.6f}, "
                     f"P_s {s['P_s_f_steady'] / 1e6:.4f} MPa)")
    return "\n".join(lines + [
        f"front at {s['x_front'] * 1e3:.3f} mm, t = {s['t_end'] * 1e6:.3f} us; {s['cells']} cells, "
        f"{s['steps']} steps ({s.get('scheme', 'explicit')} scheme"
        + scheme_class(s.get("scheme", "explicit")).describe(s)
        + f"), wall {s['wall_time']:.2f} s, compile {s.get('compile_time', 0.0):.2f} s of it "
        f"({s['cell_updates_per_s'] / 1e6:.2f} M cell-updates/s, compile excluded)",
        f"output: {s['output']}" + (f" (restart file {s['restart_file']})" if s.get("restart_file") else ""),
    ])


def _ignition_at(s: dict, pre: str, u_key: str, ratio_key: str) -> str:
    """Piston speed and local wave speed at an ignition (keys of TubeRun.summary)."""
    return (f"; piston at {s[u_key]:.3f} m/s, local wave speed {s[f'{pre}_D_local']:.1f} m/s "
            f"({_LEVEL.get(s.get(f'{pre}_D_local_level'), '')}D/D_steady = {s[ratio_key]:.4f})")


_LEVEL = {"mid-level": "mid-level front, ", "foot": "front's foot at the cell, "}


def _ignition_lines(s: dict) -> list:
    us, mm = 1e6, 1e3
    kind = "inert" if s.get("inert") else "reactive"
    out = [f"hot-spot spheres: N = {s['sphere_N']}, {kind}, {s['sphere_steps']} sphere steps "
           + ("(one per implicit bulk step), " if s.get("scheme") == "implicit" else
              f"({s['sphere_substeps']} hydro steps each), ")
           + f"{s['sphere_node_updates_per_s'] / 1e6:.1f} M node-updates/s"]
    if s.get("first_ignition_zone", "none") == "none":
        out.append("no ignition")
    else:
        out.append(f"first ignition: cell {s['first_ignition_cell']} at t = {s['first_ignition_time'] * us:.3f} us, "
                   f"{s['first_ignition_distance'] * mm:.3f} mm from the piston "
                   f"(initially {s['first_ignition_x0'] * mm:.3f} mm): {s['first_ignition_zone']} ignition"
                   + _ignition_at(s, "first_ignition", "u_piston_at_first_ignition",
                                  "first_ignition_D_local_over_D_steady"))
        if s["ignition_zone"] == "none":
            out.append(f"face ignition only (within x_face = {s['x_face'] * mm:.3f} mm of the piston): "
                       f"ignited = 0")
        elif s["ignition_cell"] != s["first_ignition_cell"]:
            out.append(f"ignition beyond the face: cell {s['ignition_cell']} at t = {s['ignition_time'] * us:.3f} us, "
                       f"{s['ignition_distance'] * mm:.3f} mm from the piston "
                       f"(initially {s['ignition_x0'] * mm:.3f} mm): {s['ignition_zone']} ignition"
                       + _ignition_at(s, "ignition", "u_piston_at_ignition", "D_local_over_D_steady"))
        out.append(f"ignited spheres: {s['n_ignited_cells']} ({s['n_ignited_face']} at the face, "
                   f"{s['n_ignited_startup']} in the start-up zone, {s['n_ignited_steady']} in the steady wave)")
    out.append(f"peak centre T_hat of the spheres that did not ignite: {s['T_hat_peak_face']:.1f} K at the face, "
               f"{s['T_hat_peak_startup']:.1f} K in the start-up zone, {s['T_hat_peak_steady']:.1f} K in the "
               f"steady wave")
    tol = s["steady_tol"]
    if "x_startup" in s:
        out.append(f"zones by distance: start-up to x_startup = {s['x_startup'] * mm:.3f} mm")
    elif np.isfinite(s["t_steady"]):
        out.append(f"wave steady (|D/D_steady - 1| <= {tol:g}) from t = {s['t_steady'] * us:.3f} us, "
                   f"front at {s['x_front_steady'] * mm:.3f} mm")
    else:
        out.append(f"wave not yet steady (|D/D_steady - 1| > {tol:g} at the end): all ignition beyond "
                   f"the face is start-up ignition")
    return out


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="meso-ddt", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp, with_up=True):
        if with_up:
            sp.add_argument("--up", type=_speed, default=85.6, help="piston speed u_p (m/s), default 85.6")
        sp.add_argument("--solid", choices=["incompressible", "murnaghan"], default=None,
                        help="solid EOS (default: incompressible)")
        sp.add_argument("--method", choices=["numba", "scipy"], default="numba")
        sp.add_argument("-N", type=int, default=100, help="radial cells of the sphere (default 100)")
        sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                        help="override a parameter (SI units), e.g. --set R=2.5e-6; repeatable")
        sp.add_argument("--solver", action="append", metavar="NAME=VALUE",
                        help="steady solver option (as in a sweep's [solver] table), e.g. --solver T_cut=1800")
        sp.add_argument("-o", "--output", default=None, help="netCDF output file")

    s = sub.add_parser("steady", help="steady compaction wave with one hot-spot sphere")
    common(s)
    s.add_argument("--inert", action="store_true", help="no reaction in the sphere")
    s.set_defaults(func=cmd_steady)

    t = sub.add_parser("threshold", help="ignition threshold piston speed (bisection)")
    common(t, with_up=False)
    t.add_argument("--tol", type=float, default=0.01, help="bisection tolerance (m/s), default 0.01")
    t.add_argument("--lo", type=float, default=1.0, help="lower bracket (m/s), must not ignite")
    t.add_argument("--hi", type=float, default=1000.0, help="upper bracket (m/s)")
    t.set_defaults(func=cmd_threshold)

    r = sub.add_parser("run", help="transient piston-driven tube run from a TOML config")
    r.add_argument("config")
    r.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE")
    r.add_argument("-o", "--output", default=None)
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.add_argument("--restart", default=None, metavar="FILE",
                   help="continue from a restart file (OUTPUT.restart.nc, see output.checkpoint_every)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check a run configuration, reporting every problem at once")
    v.add_argument("config")
    v.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE")
    v.set_defaults(func=cmd_validate)

    w = sub.add_parser("sweep", help="parameter sweep of ignition thresholds on Dask")
    w.add_argument("config")
    w.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (tcp://HOST:PORT or tls://HOST:PORT)")
    w.add_argument("--tls-ca", default=None, help="CA certificate (PEM) for a tls:// scheduler")
    w.add_argument("--tls-cert", default=None, help="client certificate (PEM) for a tls:// scheduler")
    w.add_argument("--tls-key", default=None, help="client key (PEM), if not in --tls-cert")
    w.add_argument("-o", "--output", required=True)
    w.add_argument("-q", "--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    tt = sub.add_parser("tube-threshold", help="the tube's ignition threshold (k-section on Dask)")
    tt.add_argument("config")
    tt.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE")
    tt.add_argument("--lo", type=_speed, default=None, help="lower bracket (m/s; default 0.8x the steady threshold)")
    tt.add_argument("--hi", type=_speed, default=None, help="upper bracket (m/s; default 1.2x the steady threshold)")
    tt.add_argument("--tol", type=float, default=0.05, help="bracket width to reach (m/s), default 0.05")
    tt.add_argument("--x-min", type=float, default=None, dest="x_min",
                    help="count ignition of cells initially beyond this (m; default spheres.x_face)")
    tt.add_argument("--workers", type=int, default=None,
                    help="LocalCluster processes = runs per round (default: one per core)")
    tt.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    tt.add_argument("--tls-ca", default=None)
    tt.add_argument("--tls-cert", default=None)
    tt.add_argument("--tls-key", default=None)
    tt.add_argument("-o", "--output", required=True)
    tt.add_argument("-q", "--quiet", action="store_true")
    tt.set_defaults(func=cmd_tube_threshold)

    pl = sub.add_parser("plot", help="figure of a steady, transient or sweep file")
    pl.add_argument("file")
    pl.add_argument("-o", "--output", required=True)
    pl.set_defaults(func=cmd_plot)
    return p


def main(argv=None) -> int:
    try:
        a = build_parser().parse_args(argv)
        return a.func(a)
    except ParameterError as e:
        for msg in e.errors:
            print(f"meso-ddt: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except FileNotFoundError as e:
        print(f"meso-ddt: error: {e.filename}: no such file", file=sys.stderr)
        return EXIT_USAGE
    except OutputError as e:
        print(f"meso-ddt: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as e:               # a solver that could not go on: say why, in one line
        if os.environ.get("MESO_DDT_TRACEBACK"):
            raise
        print(f"meso-ddt: solver failure: {' '.join(str(e).split())} "
              f"(set MESO_DDT_TRACEBACK=1 for the traceback)", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt as e:
        print(f"meso-ddt: interrupted{': ' + str(e) if str(e) else ''}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
