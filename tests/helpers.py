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
