#!/usr/bin/env python
"""Paper Fig. 4: localized heating through the inert compaction wave at
u_p = 85.6 m/s: n, n_c, r_c (and r_o), S_hat, T_hat(xi, r), hot-spot mass
fraction.

    python scripts/fig4.py -o fig4.png [--file steady_inert.nc] [--up 85.6]
"""
from _figcommon import done, steady_args, steady_dataset

if __name__ == "__main__":
    a = steady_args(__doc__.split("\n\n")[0], "fig4.png", 85.6, inert=True)
    ds = steady_dataset(a, inert=True)
    from meso_ddt.figures import fig4, save
    done(save(fig4(ds), a.output), ds)
