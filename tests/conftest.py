import os

from hypothesis import settings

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
