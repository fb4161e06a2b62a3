import os
import sys

import pytest
from hypothesis import settings

# tests/ mirrors the package (tests/transient/test_implicit.py tests
# meso_ddt/transient/implicit.py, ...); every folder is a package, so test
# files in two folders may share a name. The shared helpers (helpers,
# exact_riemann, reference_cases, closure_tanh) stay here in tests/ and are
# imported by their plain names from every folder: this directory on sys.path.
TESTS = os.path.dirname(os.path.abspath(__file__))
if TESTS not in sys.path:
    sys.path.insert(0, TESTS)

# headless plotting everywhere in the suite
os.environ.setdefault("MPLBACKEND", "Agg")

# Property tests: derandomized in CI (the same examples on every run, so a
# red build is reproducible and not a lucky draw), random locally (new
# examples each run, the failures kept in .hypothesis/). The profile is
# HYPOTHESIS_PROFILE if set, else "ci" where the CI variable is set
# (.ci/run sets it, as CI services do), else "dev".
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


def pytest_sessionstart(session):
    """On a cold Numba cache (a fresh clone, as CI runs), compile the
    reference run's bulk and sphere kernels side by side before the first
    test, as a first ``meso-ddt run`` does (meso_ddt.warmup); on a warm
    cache this returns at once. MESO_DDT_WARMUP=0 turns it off."""
    from meso_ddt.warmup import for_test_session
    for_test_session()


# The steady solutions several test files assert on, computed once per
# session instead of once in each (the threshold is a bisection of about
# 17 solves; warm, both are well under a second, so the gain is small, but
# the tests read one result): closure A, incompressible, N = 100, the
# paper's Section 4 case (tests/steady/test_solver.py,
# tests/closures/test_closure_b.py).
@pytest.fixture(scope="session")
def steady_inert_a():
    """``solve(85.6, inert=True)``: the inert wave of the paper's Section 4."""
    from meso_ddt.steady import solve
    return solve(85.6, inert=True)


@pytest.fixture(scope="session")
def steady_threshold_a():
    """``threshold()``: the reference ignition threshold (N = 100, tol =
    0.01 m/s, DESIGN 5: 85.59 m/s)."""
    from meso_ddt.steady import threshold
    return threshold()


@pytest.fixture(scope="session")
def loopback():
    """One 2-worker process cluster on 127.0.0.1 (helpers.loopback_cluster,
    as the package starts one) for every test that passes a scheduler
    address or a client: each worker process starts, imports the package
    and loads the Numba cache once per session instead of once per test
    file. Tests of the package starting its own cluster (``n_workers=``,
    ``--workers``), of TLS or of a failing scheduler keep their own."""
    from helpers import loopback_cluster
    cluster = loopback_cluster(2)
    yield cluster
    cluster.close()
