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
