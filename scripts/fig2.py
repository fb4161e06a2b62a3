#!/usr/bin/env python
"""Paper Fig. 2: bulk phi, u, P_s and T through the inert steady compaction
wave at u_p = 85.6 m/s (R = 25 um, gamma = 12).

    python scripts/fig2.py -o fig2.png [--file steady_inert.nc] [--up 85.6]
"""
from _figcommon import done, steady_args, steady_dataset

if __name__ == "__main__":
    a = steady_args(__doc__.split("\n\n")[0], "fig2.png", 85.6, inert=True)
    ds = steady_dataset(a, inert=True)
    from meso_ddt.figures import fig2, save
    done(save(fig2(ds), a.output), ds)
