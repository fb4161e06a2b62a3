"""Small helpers the tests share."""
from meso_ddt.transient import TubeRun


def simulate(config, **kw):
    """Run a tube problem; returns (frames Dataset or None, summary dict,
    Bulk) with the run's Spheres as ``bulk.spheres``."""
    run = TubeRun(config, **kw)
    ds = run.run()
    run.bulk.spheres = run.spheres
    return ds, run.summary, run.bulk
