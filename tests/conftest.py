import os

# headless plotting everywhere in the suite
os.environ.setdefault("MPLBACKEND", "Agg")
