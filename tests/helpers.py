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
    Bulk) with the run's Spheres as ``bulk.spheres``."""
    run = TubeRun(config, **kw)
    ds = run.run()
    run.bulk.spheres = run.spheres
    return ds, run.summary, run.bulk


def sphere_energy_error(cfg, t_end):
    """Advance a coupled run of ``cfg`` to ``t_end`` (s), checking after
    every sphere step that each cell's sphere holds the bulk thermal energy
    e - e_cold - B; returns (largest difference (J/kg), Bulk, Spheres,
    final bulk thermal energy per cell)."""
    import numpy as np

    from meso_ddt.transient.spheres import thermal_energy
    from meso_ddt.transient.tuberun import initial_bulk, make_spheres
    b = initial_bulk(cfg)
    s = make_spheres(cfg)
    e_th = np.zeros(cfg.n_cells)
    worst = 0.0
    while b.t < t_end:
        s.advance_chunk(b, t_end)
        thermal_energy(b.q, b.model.m, e_th)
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


def loopback_cluster(n_workers):
    """A LocalCluster as the package starts one (meso_ddt.studies.cluster):
    processes of one single-threaded worker each, on 127.0.0.1 only."""
    from dask.distributed import LocalCluster

    from meso_ddt.studies.cluster import LOCAL_SCHEDULER_KWARGS, WORKER_ENV
    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, scheduler_kwargs=LOCAL_SCHEDULER_KWARGS, env=WORKER_ENV)
