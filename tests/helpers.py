"""Small helpers the tests share."""
from meso_ddt import plugins
from meso_ddt.transient import TubeRun

# every registered closure and solid: the suites that take these run over
# the registry, so a new plug-in is tested without editing the tests
CLOSURES = plugins.names("closure")
SOLIDS = plugins.names("solid")
COMPRESSIBLE_SOLIDS = tuple(n for n in SOLIDS if plugins.get("solid", n).compressible)


def simulate(config, **kw):
    """Run a tube problem; returns (frames Dataset or None, summary dict,
    bulk) with the run's Spheres as ``bulk.spheres``."""
    run = TubeRun(config, **kw)
    ds = run.run()
    run.bulk.spheres = run.spheres
    return ds, run.summary, run.bulk


def sphere_energy_error(cfg, t_end):
    """Advance a coupled run of ``cfg`` to ``t_end`` (s), checking after
    every sphere step that each cell's sphere holds the bulk thermal energy
    e - e_cold - B; returns (largest difference (J/kg), bulk, Spheres,
    final bulk thermal energy per cell)."""
    import numpy as np

    from meso_ddt.transient.tuberun import initial_bulk, make_spheres
    b = initial_bulk(cfg)
    s = make_spheres(cfg)
    e_th = np.zeros(cfg.n_cells)
    worst = 0.0
    while b.t < t_end:
        rec = b.step(t_end)
        if rec is not None:
            s.advance(rec)
        b.thermal_energy(e_th)
        worst = max(worst, float(np.max(np.abs(s.sphere_energy() - e_th))))
    return worst, b, s, e_th


# a 3 mm tube of 150 cells with small spheres: each run takes about a second
TINY_TUBE = """
[params]
solid = "murnaghan"
[piston]
u_p = 80.0
drive = "ramp"
[grid]
length = 3.0e-3
dx = 2.0e-5
[run]
front_fraction = 0.8
[spheres]
N = 24
substeps = 10
"""


# a 2 mm coupled tube, 100 cells, frames every 0.25 us, run to t_end
# (format it): for the restart, crash and health tests
SMALL_COUPLED = """
[params]
phi0 = 0.655
[piston]
u_p = 85.6
drive = "ramp"
t_ramp = 2e-6
[grid]
length = 2.0e-3
dx = 2.0e-5
[run]
t_end = {t_end}
[spheres]
N = 20
substeps = 5
stop = "never"
[output]
frame_every = 2.5e-7
"""


def loopback_cluster(n_workers):
    """A LocalCluster as the package starts one (meso_ddt.studies.cluster):
    processes of one single-threaded worker each, on 127.0.0.1 only."""
    from dask.distributed import LocalCluster

    from meso_ddt.studies.cluster import LOCAL_SCHEDULER_KWARGS, WORKER_ENV
    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, scheduler_kwargs=LOCAL_SCHEDULER_KWARGS, env=WORKER_ENV)


# The CF-1.11 checks whose findings are functions of a file's structure
# alone: its dimensions (names, unlimited or not), its variables (names,
# types, dimensions, every attribute with its value) and the global
# attributes the checker reads to classify variables (CF_GLOBALS); they read
# no data values (compliance-checker 6.1's cf/cf_1_6.py and cf/util.py use
# only ``len(var.dimensions)`` and ``var.ndim`` of the shapes). Together they
# are over 90 % of the checker's time on a transient file (56 variables:
# about 15 s on 2 cores), so they run once per structure per session, and
# another file of the same structure (another case of the same kind) gets
# their findings with only the data-reading checks run on it.
CF_STRUCTURAL = ("check_grid_coordinates", "check_reduced_horizontal_grid", "check_duplicate_axis",
                 "check_aux_coordinates", "check_coordinates_attribute_format", "check_units",
                 "check_standard_name", "check_spatiotemporal_dims_have_coordinate_vars")
CF_GLOBALS = ("Conventions", "featureType", "platform", "instrument", "standard_name_vocabulary")
_CF_STRUCTURAL_FINDINGS: dict = {}      # cf_structure(path) -> errors of the CF_STRUCTURAL checks


def cf_structure(path) -> tuple:
    """What the CF_STRUCTURAL checks read of the netCDF file ``path``, as a
    hashable value: equal for two files, equal findings."""
    import netCDF4
    with netCDF4.Dataset(str(path)) as nc:
        glob = tuple((k, str(nc.getncattr(k))) for k in CF_GLOBALS if k in nc.ncattrs())
        dims = tuple((k, d.isunlimited()) for k, d in nc.dimensions.items())
        var = tuple((k, str(v.dtype), v.dimensions, tuple((a, repr(v.getncattr(a))) for a in v.ncattrs()))
                    for k, v in nc.variables.items())
    return glob, dims, var


def _cf_run(path, **select) -> list[str]:
    """The high-priority findings of the CF-1.11 checker's checks chosen by
    ``select`` (``include_checks`` or ``skip_checks`` of CheckSuite.run_all)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the checker's own deprecation warnings
        from compliance_checker.base import BaseCheck
        from compliance_checker.suite import CheckSuite
        suite = CheckSuite()
        suite.load_all_available_checkers()
        ds = suite.load_dataset(str(path))
        try:
            results, failures = suite.run_all(ds, ["cf:1.11"], **select)["cf:1.11"]
        finally:
            ds.close()
    assert not failures, f"the checker itself failed on {path}: {failures}"
    out = []
    for r in results:
        v = r.value
        passed = v if isinstance(v, bool) else v[0] == v[1]
        if r.weight == BaseCheck.HIGH and not passed:
            out.extend(r.msgs or [r.name])
    return out


def cf_errors(path) -> list[str]:
    """The errors (high-priority findings) of the CF-1.11 checker
    (compliance-checker, as ``compliance-checker --test=cf:1.11 FILE``)
    on the netCDF file ``path``; [] when it has none. Every check runs on
    the file, except that the CF_STRUCTURAL checks' findings are taken from
    an earlier file of the same cf_structure where there was one."""
    key = cf_structure(path)
    if key not in _CF_STRUCTURAL_FINDINGS:
        _CF_STRUCTURAL_FINDINGS[key] = _cf_run(path, include_checks=list(CF_STRUCTURAL))
    return _CF_STRUCTURAL_FINDINGS[key] + _cf_run(path, skip_checks=list(CF_STRUCTURAL))


def group_as_file(path, group, out) -> str:
    """Copy one group of a netCDF4 file (a sweep) to a file of its own, the
    root's global attributes with the group's, every variable as stored
    (type, fill value, attributes), so the CF checker sees it whole."""
    import netCDF4
    with netCDF4.Dataset(str(path)) as src, netCDF4.Dataset(str(out), "w", format="NETCDF4") as dst:
        g = src.groups[group]
        dst.setncatts({**{k: src.getncattr(k) for k in src.ncattrs()}, **{k: g.getncattr(k) for k in g.ncattrs()}})
        for name, d in g.dimensions.items():
            dst.createDimension(name, None if d.isunlimited() else len(d))
        for name, v in g.variables.items():
            fill = v.getncattr("_FillValue") if "_FillValue" in v.ncattrs() else False
            w = dst.createVariable(name, v.datatype, v.dimensions, fill_value=fill)
            w.setncatts({k: v.getncattr(k) for k in v.ncattrs() if k != "_FillValue"})
            v.set_auto_maskandscale(False)
            w.set_auto_maskandscale(False)
            w[...] = v[...]
    return str(out)


def smooth_bulk(n, model, length=1e-3, order=2, limiter="vanleer", compaction=True):
    """The smooth problem of the order tests (both bulk schemes): a bed of
    initial length ``length`` (m) in ``n`` cells between walls (u = 0 at
    both ends), rho_s and phi perturbed by mirror-symmetric cosines (1.5e-3
    and 0.01), phi_tilde at equilibrium, at rest; an ExplicitBulk, not
    advanced (``ImplicitBulk.from_state`` makes it implicit)."""
    import numpy as np

    from meso_ddt.transient.muscl import LIMITERS
    from meso_ddt.transient.stepper import ExplicitBulk
    p = model.params
    dm = 1600.0 * length / n
    m = (np.arange(n) + 0.5) * dm
    phi = 0.80 + 0.01 * np.cos(np.pi * m / (n * dm))
    rs = p.rho_s0 * (1.0 + 1.5e-3 * np.cos(2 * np.pi * m / (n * dm)))
    pt = model.f(phi)
    x_f = np.concatenate([[0.0], np.cumsum(dm / (rs * phi))])
    E = model.e_cold(rs) + model.B(phi, pt)
    return ExplicitBulk.of(1.0 / (rs * phi), np.zeros(n), E, phi, pt, x_f, model, dm=dm, mu_c=p.mu_c,
                           mu_tilde=p.mu_tilde, cfl=0.8, order=order, limiter=LIMITERS[limiter], compaction=compaction,
                           equilibrium=True, drive=0, u_p=0.0, u_wall=0.0)


def assert_conserved(b, vol0, rtol=1e-12):
    """Conservation of a bulk ``b`` driven by the piston against a fixed
    wall, to ``rtol``: the cells' volume is the faces' span (``vol0`` the
    initial span, m), momentum = piston impulse - wall impulse, energy =
    piston work (the wall does none) (per unit area, from ``b.acc``)."""
    import numpy as np
    assert abs(np.sum(b.V) * b.dm - (b.x_f[-1] - b.x_f[0])) <= rtol * vol0
    I_p, W_p, I_w, W_w = b.acc[:4]
    assert W_w == 0.0
    assert abs(b.momentum() - (I_p - I_w)) <= rtol * I_p
    assert abs(b.energy() - W_p) <= rtol * W_p
