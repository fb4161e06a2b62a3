import os
import sys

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
