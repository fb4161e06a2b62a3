"""``meso-ddt`` command line (README, "What it computes"; docs/index.md), a
thin layer on the Python API (:mod:`meso_ddt.api`, docs/python.md): each
command parses its arguments, calls the API's ``compute_*`` function, which
checks everything and writes the file, and prints the summary.

Subcommands: ``steady``, ``threshold``, ``run``, ``validate``, ``sweep``,
``tube-threshold``, ``plot``. Units at this edge: speeds in m/s, lengths in
the file are SI. ``--set NAME=VALUE`` (a parameter, meaning
``params.NAME``) or ``--set SECTION.KEY=VALUE`` everywhere. Bad input gives
one line per problem naming the parameter, the value and the allowed
range, exit code 2, and no traceback.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from . import api, ioerrors, warmup
from .output import OutputError, scalars
from .params import ParameterError
from .records import IgnitionRecord

DESCRIPTION = ("meso-ddt: compaction-induced hot spots and ignition in granular HMX (Gonthier's reactive "
               "compaction model). Every command is also a Python function: import meso_ddt as md "
               "(docs/python.md). SI units; --set NAME=VALUE for a parameter, --set SECTION.KEY=VALUE "
               "for a run file's key.")
EXIT_USAGE = 2
EXIT_FAILURE = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message):                   # one line, exit 2
        raise ParameterError([f"{self.prog}: {message}"])


def _solid(a) -> dict:
    """``--solid`` as a parameter."""
    return {"solid": a.solid} if a.solid else {}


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
    warmup.for_steady(a.set, _solid(a), a.method, a.output)   # on a cold cache, compile side by side
    p, ds, wall, compile_s = api.compute_steady(a.up, a.set, _solid(a), a.inert, a.N, a.method,
                                                _solver_options(a.solver), a.output)
    print(steady_summary(ds, p, a.inert, wall, compile_s, a.output))
    return 0


def cmd_threshold(a):
    warmup.for_steady(a.set, _solid(a), a.method, a.output)   # on a cold cache, compile side by side
    p, r = api.compute_threshold(a.set, _solid(a), a.lo, a.hi, a.tol, a.N, a.method,
                                 _solver_options(a.solver), a.output)
    print(threshold_summary(r, p, a.output))
    return 0


def cmd_validate(a):
    """A run configuration, or a sweep configuration (one with [[sweep]]
    tables), checked whole."""
    from . import tomlio
    doc, _ = tomlio.read(a.config)
    if "sweep" in doc:
        if a.set:
            raise ParameterError(["--set applies to run configurations; edit the sweep file instead"])
        cfg = api.sweep_config(a.config)
        kind = "transient tube runs" if cfg.kind == "transient" else "steady ignition thresholds"
        print(f"{a.config}: valid sweep of {kind} ({_count(cfg.n_points, 'point')} in "
              f"{_count(len(cfg.sweeps), 'sweep')}: {', '.join(s.name for s in cfg.sweeps)})")
        print(sweep_models(cfg))
        return 0
    cfg = api.run_config(a.config, a.set)
    print(f"{a.config}: valid ({cfg.n_cells} cells, u_p = {cfg.u_p:g} m/s, drive {cfg.drive}, "
          f"solid {cfg.params.solid}, closure {cfg.params.closure})")
    return 0


def cmd_run(a):
    warmup.for_run(a.config, a.set, a.output)         # on a cold cache, compile side by side
    cfg, summary = api.compute_run(a.config, a.set, a.output, progress=not a.quiet, restart=a.restart)
    print(run_summary(cfg, summary))
    return 0


def cmd_sweep(a):
    from .studies import make_security
    security = make_security(a.tls_ca, a.tls_cert, a.tls_key)
    t0 = time.perf_counter()
    cfg, tree = api.compute_sweep(a.config, a.output, a.workers, None, a.scheduler, security,
                                  progress=not a.quiet)
    print(sweep_summary(cfg, tree, time.perf_counter() - t0, a.output))
    return 0


def cmd_tube_threshold(a):
    from .studies import make_security
    security = make_security(a.tls_ca, a.tls_cert, a.tls_key)
    cfg, ds = api.compute_tube_threshold(a.config, a.set, a.lo, a.hi, a.tol, a.x_min, a.workers, None,
                                         a.scheduler, security, a.output, progress=not a.quiet)
    print(tube_summary(cfg, ds, a.output))
    return 0


def cmd_plot(a):
    api.plot(a.file, a.output)
    print(f"written {a.output}")
    return 0


# -- summaries: one function per command ---------------------------------------
def _count(n: int, what: str) -> str:
    """``1 sweep``, ``2 sweeps``."""
    return f"{n} {what}{'' if n == 1 else 's'}"


def _model(p, tail: str = "") -> str:
    """The model line of every summary (and the closure-A note where it applies)."""
    note = api.closure_note(p)
    return f"model: {p.solid} solid, closure {p.closure}{tail}" + (f"\n{note}" if note else "")


def steady_summary(ds, p, inert, wall, compile_s, output) -> str:
    """What ``meso-ddt steady`` prints."""
    at = scalars(ds)
    lines = [
        f"steady compaction wave: u_p = {at['u_p']:.4g} m/s, {'inert' if inert else 'reactive'}, "
        f"N = {at['N']}, method {at['method']}",
        _model(p),
        f"  wave speed D          {at['D']:.3f} m/s",
        f"  end state             phi_f = {at['phi_f']:.5f}, P_s = {at['P_s_f'] / 1e6:.3f} MPa",
        f"  bulk T, end of path   {float(ds['T'][-1]):.2f} K",
        f"  r_c start -> end      {at['r_c0'] * 1e6:.3f} -> {float(ds.r_c[-1]) * 1e6:.3f} um",
        f"  peak S_hat            {at['S_hat_peak'] / 1e15:.3f} GW/cm^3 at phi = {at['phi_at_S_hat_peak']:.3f}",
        f"  peak centre T_hat     {at['T_hat_peak']:.2f} K at xi = {at['xi_peak'] * 1e3:.3f} mm",
    ]
    if not inert:
        if at["ignited"]:
            lines.append(f"  IGNITED               {at['message']}; "
                         f"t = {at['t_ignition'] * 1e6:.3f} us after compaction starts"
                         + (f" (the front, phi's mid-level, passes at {at['t_front'] * 1e6:.3f} us)"
                            if math.isfinite(at['t_front']) else " (before the front, phi's mid-level, passes)")
                         + f", xi = {at['xi_ignition'] * 1e3:.3f} mm")
        else:
            lines.append(f"  not ignited           ({at['message']})")
    if "size_class" in ds.dims:          # docs/size_classes.md
        lines.append(f"  size classes ({ds.attrs.get('partition', 'mass')}), profiles above of class "
                     f"{int(ds['ignited_class']) if int(ds['ignited_class']) >= 0 else '(hottest)'}:")
        for k in range(ds.sizes["size_class"]):
            c = ds.isel(size_class=k)
            lines.append(f"    class {k}: R = {float(c.R) * 1e6:g} um, w = {float(c.w):.4g}, share "
                         f"{float(c.share):.4f}: peak centre T_hat {float(c.class_T_hat_peak):.2f} K"
                         + (", IGNITED" if int(c.class_ignited) else ""))
    lines.append(f"  wall time             {wall:.3f} s (compile {compile_s:.3f} s of it)")
    if output:
        lines.append(f"  written               {output}")
    return "\n".join(lines)


def threshold_summary(r, p, output) -> str:
    """What ``meso-ddt threshold`` prints."""
    lines = [f"ignition threshold: u_p = {r.u_p_threshold:.3f} m/s "
             f"(no ignition at {r.u_p_lo:.4f}, ignition at {r.u_p_hi:.4f}; "
             f"{r.n_solves} solves, {r.wall_time:.2f} s, compile {r.compile_time:.2f} s of it; N = {r.N})",
             _model(p)]
    if output:
        lines.append(f"written {output}")
    return "\n".join(lines)


def run_summary(cfg, s: dict) -> str:
    """What ``meso-ddt run`` prints: why it stopped, the model, the run."""
    return "\n".join([stop_reason(cfg, s),
                      _model(cfg.params, " (steady values below are for this pair)"),
                      transient_summary(s)])


def stop_reason(cfg, s: dict) -> str:
    """Why the run ended (the progress bar stops there): ``stopped: ...``."""
    stop = cfg.spheres.stop if cfg.spheres.enabled else "never"
    rec = IgnitionRecord.decode(s) if "sphere_N" in s else None
    if stop == "beyond-face" and rec is not None and rec.beyond_face is not None:
        return "stopped: first ignition beyond the face (stop = beyond-face)"
    if stop == "any" and rec is not None and rec.anywhere is not None:
        return "stopped: first ignition (stop = any)"
    if cfg.t_end is not None and s["t_end"] >= cfg.t_end * (1.0 - 1e-9):
        return f"stopped: t = run.t_end = {cfg.t_end * 1e6:g} us"
    return (f"stopped: the front reached run.front_fraction = {cfg.front_fraction:g} of the bed "
            f"({cfg.front_fraction * cfg.length * 1e3:g} mm)")


def sweep_summary(cfg, tree, wall, output) -> str:
    """What ``meso-ddt sweep`` prints: the table, the model, the counts."""
    from .studies import summary_table
    at = tree.attrs
    return "\n".join([
        summary_table(tree), sweep_models(cfg),
        f"{at.get('n_done', '?')} of {_count(int(at.get('n_points', 0)), 'point')} done "
        f"({at.get('n_computed', '?')} computed now, {at.get('n_failed', 0)} failed), "
        f"{wall:.1f} s; written {output}"])


def sweep_models(cfg) -> str:
    """``model: SOLID solid, closure C`` of a sweep config (each pair its sweeps use)."""
    transient = cfg.kind == "transient"
    base = dict((cfg.base or {}).get("params", {})) if transient else {}
    pairs = []
    for spec in cfg.sweeps:
        p = {**base, **spec.params}
        pair = (p.get("solid", "murnaghan" if transient else "incompressible"), p.get("closure", "A"))
        if pair not in pairs:
            pairs.append(pair)
    return "model: " + "; ".join(f"{s} solid, closure {c}" for s, c in pairs)


def tube_summary(cfg, ds, output) -> str:
    """What ``meso-ddt tube-threshold`` prints."""
    from .studies.tube import summary_text
    return "\n".join([_model(cfg.params), summary_text(ds), f"written {output}"])


def transient_summary(s: dict) -> str:
    """The summary of a tube run (``meso-ddt run``), SI values shown in us and mm.
    A run that stopped before its wave formed (``wave_formed`` 0) prints no
    wave speed; it gives the local wave speed at the igniting cell instead.
    The bulk scheme describes its own statistics."""
    from .transient.schemes import scheme_class
    lines = []
    rec = IgnitionRecord.decode(s) if "sphere_N" in s else None
    if rec is not None:
        lines += _ignition_lines(s, rec)
    if s.get("size_classes"):           # docs/size_classes.md
        sc = s["size_classes"]
        lines.append(f"size classes: first ignition by class {sc['ignited_class']}, beyond the face by class "
                     f"{sc['ignition_class']}" if sc["ignited_class"] >= 0 else "size classes: no class ignited")
        for k in range(len(sc["R"])):
            lines.append(f"  class {k}: R = {sc['R'][k] * 1e6:g} um, w = {sc['w'][k]:.4g}, share "
                         f"{sc['share'][k]:.4f}: peak centre T_hat {sc['class_T_hat_peak'][k]:.2f} K, "
                         f"{sc['class_n_ignited'][k]} cells ignited")
    if s.get("wave_formed", 1):
        lines.append(f"wave speed D = {s['D_measured']:.4f} m/s (steady {s['D_steady']:.4f}, "
                     f"rel. diff {s['D_rel_error']:+.2e})")
    else:
        text = (f"the wave had not formed when the run stopped (no wave speed measured; "
                f"steady D {s['D_steady']:.4f} m/s)")
        g = None if rec is None else rec.beyond_face or rec.anywhere
        if g is not None:
            text += (f"; at the igniting cell {g.cell}: local wave speed {g.D_local:.1f} m/s "
                     f"({_LEVEL.get(g.D_local_level, '')}D/D_steady = {g.D_ratio:.4f})")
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


def _ignition_line(what: str, g) -> str:
    """One ignition (a :class:`~meso_ddt.records.Ignition`): where, when,
    its zone, the piston speed and the local wave speed then."""
    return (f"{what}: cell {g.cell} at t = {g.time * 1e6:.3f} us, {g.distance * 1e3:.3f} mm from the piston "
            f"(initially {g.x0 * 1e3:.3f} mm): {g.zone} ignition; piston at {g.u_piston:.3f} m/s, "
            f"local wave speed {g.D_local:.1f} m/s ({_LEVEL.get(g.D_local_level, '')}D/D_steady = {g.D_ratio:.4f})")


# the zones' words in the summary (face, start-up, steady): with a peak, and without one
ZONE_WORDS = (("at the face", "none at the face"), ("in the start-up zone", "none in the start-up zone"),
              ("in the steady wave", "none reached the steady wave"))
_LEVEL = {"mid-level": "mid-level front, ", "foot": "front's foot at the cell, "}


def _ignition_lines(s: dict, rec) -> list:
    """The spheres' and the ignition record's lines (``rec`` an
    :class:`~meso_ddt.records.IgnitionRecord`)."""
    us, mm = 1e6, 1e3
    kind = "inert" if s.get("inert") else "reactive"
    if s.get("sphere_rate") == "multi":
        each = "(multirate: each sphere over 1 to " + f"{s['sphere_max_lag']} bulk steps), "
    elif s.get("scheme") == "implicit":
        each = "(one per implicit bulk step), "
    else:
        each = f"({s['sphere_substeps']} hydro steps each), "
    out = [f"hot-spot spheres: N = {s['sphere_N']}, {kind}, {s['sphere_steps']} sphere steps " + each
           + f"{s['sphere_node_updates']:.3g} node-updates, "
           + f"{s['sphere_node_updates_per_s'] / 1e6:.1f} M node-updates/s"]
    first, beyond = rec.anywhere, rec.beyond_face
    if first is None:
        out.append("no ignition")
    else:
        out.append(_ignition_line("first ignition", first))
        if beyond is None:
            out.append(f"face ignition only (within x_face = {rec.x_face * mm:.3f} mm of the piston): "
                       f"ignited = 0")
        elif beyond.cell != first.cell:
            out.append(_ignition_line("ignition beyond the face", beyond))
        face, startup, steady = rec.zones
        out.append(f"ignited spheres: {rec.n_ignited_cells} ({face.n_ignited} at the face, "
                   f"{startup.n_ignited} in the start-up zone, {steady.n_ignited} in the steady wave)")
    out.append("peak centre T_hat of the spheres that did not ignite: " + ", ".join(
        f"{zone.T_hat_peak:.1f} K {where}" if np.isfinite(zone.T_hat_peak) else none
        for zone, (where, none) in zip(rec.zones, ZONE_WORDS)))
    tol = rec.steady_tol
    if rec.x_startup is not None:
        out.append(f"zones by distance: start-up to x_startup = {rec.x_startup * mm:.3f} mm")
    elif np.isfinite(rec.t_steady):
        out.append(f"wave steady (|D/D_steady - 1| <= {tol:g}) from t = {rec.t_steady * us:.3f} us, "
                   f"front at {rec.x_front_steady * mm:.3f} mm")
    else:
        out.append(f"wave not yet steady (|D/D_steady - 1| > {tol:g} at the end): all ignition beyond "
                   f"the face is start-up ignition")
    return out


def _set_option(sp):
    sp.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="change a setting (SI units), repeatable: NAME=VALUE for a parameter "
                         "(params.NAME), e.g. --set phi0=0.7, or SECTION.KEY=VALUE, e.g. --set grid.dx=1e-5")


def _workers_option(sp, text="LocalCluster processes on 127.0.0.1 (default: one per core)"):
    sp.add_argument("--workers", type=int, default=None, help=text)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="meso-ddt", description=DESCRIPTION)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp, with_up=True):
        if with_up:
            sp.add_argument("--up", type=_speed, default=85.6, help="piston speed u_p (m/s), default 85.6")
        sp.add_argument("--solid", choices=["incompressible", "murnaghan"], default=None,
                        help="solid EOS (default: incompressible)")
        sp.add_argument("--method", choices=["numba", "scipy"], default="numba")
        sp.add_argument("-N", type=int, default=100, help="radial cells of the sphere (default 100)")
        _set_option(sp)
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
    _set_option(r)
    r.add_argument("-o", "--output", required=True, help="netCDF output file (frames streamed to it)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.add_argument("--restart", default=None, metavar="FILE",
                   help="continue from a restart file (OUTPUT.restart.nc, see output.checkpoint_every)")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="check a run configuration, reporting every problem at once")
    v.add_argument("config")
    _set_option(v)
    v.set_defaults(func=cmd_validate)

    w = sub.add_parser("sweep", help="parameter sweep of ignition thresholds on Dask")
    w.add_argument("config")
    w.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (tcp://HOST:PORT or tls://HOST:PORT)")
    w.add_argument("--tls-ca", default=None, help="CA certificate (PEM) for a tls:// scheduler")
    w.add_argument("--tls-cert", default=None, help="client certificate (PEM) for a tls:// scheduler")
    w.add_argument("--tls-key", default=None, help="client key (PEM), if not in --tls-cert")
    _workers_option(w)
    w.add_argument("-o", "--output", required=True)
    w.add_argument("-q", "--quiet", action="store_true")
    w.set_defaults(func=cmd_sweep)

    tt = sub.add_parser("tube-threshold", help="the tube's ignition threshold (k-section on Dask)")
    tt.add_argument("config")
    _set_option(tt)
    tt.add_argument("--lo", type=_speed, default=None, help="lower bracket (m/s; default 0.8x the steady threshold)")
    tt.add_argument("--hi", type=_speed, default=None, help="upper bracket (m/s; default 1.2x the steady threshold)")
    tt.add_argument("--tol", type=float, default=0.05, help="bracket width to reach (m/s), default 0.05")
    tt.add_argument("--x-min", type=float, default=None, dest="x_min",
                    help="count ignition of cells initially beyond this (m; default spheres.x_face)")
    _workers_option(tt, "LocalCluster processes = runs per round (default: one per core)")
    tt.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    tt.add_argument("--tls-ca", default=None)
    tt.add_argument("--tls-cert", default=None)
    tt.add_argument("--tls-key", default=None)
    tt.add_argument("-o", "--output", required=True)
    tt.add_argument("-q", "--quiet", action="store_true")
    tt.set_defaults(func=cmd_tube_threshold)

    pl = sub.add_parser("plot", help="figure of a steady, transient, sweep or tube-threshold file")
    pl.add_argument("file")
    pl.add_argument("-o", "--output", required=True)
    pl.set_defaults(func=cmd_plot)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else [str(x) for x in argv]
    a = None
    try:
        a = build_parser().parse_args(argv)
        return a.func(a)
    except ioerrors.WriteFailure as e:      # a full disk, a refused write: not a solver failure
        print(f"meso-ddt: error: {ioerrors.failure_line(e, argv)}", file=sys.stderr)
        return EXIT_FAILURE
    except ParameterError as e:
        for msg in e.errors:
            print(f"meso-ddt: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except FileNotFoundError as e:
        print(f"meso-ddt: error: {e.filename}: no such file", file=sys.stderr)
        return EXIT_USAGE
    except OutputError as e:                # a result file that could not be written, after the work
        if getattr(a, "output", None):
            failed = ioerrors.failure(e.__context__ or e, a.output)
            print(f"meso-ddt: error: {ioerrors.failure_line(failed, argv)}", file=sys.stderr)
            return EXIT_FAILURE
        print(f"meso-ddt: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as e:               # a solver that could not go on: say why, in one line
        if os.environ.get("MESO_DDT_TRACEBACK"):
            raise
        if ioerrors.is_library_write_error(e) and getattr(a, "output", None):
            print(f"meso-ddt: error: {ioerrors.failure_line(ioerrors.failure(e, a.output), argv)}",
                  file=sys.stderr)
            return EXIT_FAILURE
        print(f"meso-ddt: solver failure: {' '.join(str(e).split())} "
              f"(set MESO_DDT_TRACEBACK=1 for the traceback)", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt as e:
        print(f"meso-ddt: {ioerrors.interrupted_line(e, argv)}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
