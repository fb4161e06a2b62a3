#!/usr/bin/env python
"""x-t diagrams (phi, P, hot-spot T_hat_max) and hot-spot history of a
transient run (meso-ddt run CONFIG.toml -o run.nc).

    python scripts/fig_transient.py run.nc -o run.png [--cells 0 100 500]
"""
import argparse

import _figcommon  # noqa: F401

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("-o", "--output", default="transient.png")
    ap.add_argument("--cells", type=int, nargs="+", default=None,
                    help="positions (indices along the file's cell dimension) for the history panel "
                         "(default: the first ignitions' cells and one cell of each zone the front reached)")
    a = ap.parse_args()
    import xarray as xr

    from meso_ddt.figures import fig_transient, save
    with xr.open_dataset(a.file) as ds:
        ds = ds.drop_vars(["T_hat", "lam_hat"], errors="ignore").load()
    print(f"written {save(fig_transient(ds, cells=a.cells), a.output)}")
