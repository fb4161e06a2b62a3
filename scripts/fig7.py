#!/usr/bin/env python
"""Paper Fig. 7: sensitivity of the ignition threshold to gamma, Pc/Y, PY/Y
and R, from a sweep file (meso-ddt sweep runs/fig7.toml -o fig7.nc). With
--run, the sweep is run (or resumed) first.

    python scripts/fig7.py fig7.nc -o fig7.png [--run [--config runs/fig7.toml]]
"""
import argparse
import os
import sys

import _figcommon  # noqa: F401  (puts the repository on sys.path)

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", nargs="?", default="fig7.nc")
    ap.add_argument("-o", "--output", default="fig7.png")
    ap.add_argument("--run", action="store_true", help="run (or resume) the sweep first")
    ap.add_argument("--config", default=os.path.join(os.path.dirname(__file__), "..", "runs", "fig7.toml"))
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args()
    from meso_ddt.figures import fig7, save
    from meso_ddt.studies import open_sweeps, run_sweeps, summary_table
    if a.run:
        run_sweeps(a.config, a.file, scheduler=a.scheduler)
    if not os.path.exists(a.file):
        sys.exit(f"{a.file}: no such file (run: meso-ddt sweep runs/fig7.toml -o {a.file}, or use --run)")
    print(summary_table(a.file))
    print(f"written {save(fig7(open_sweeps(a.file)), a.output)}")
