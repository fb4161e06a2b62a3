#!/usr/bin/env python
"""Paper Fig. 6: bulk temperature and reaction progress through the reactive
compaction wave just below the ignition threshold (default 85.58 m/s; see
fig5.py for why not 85.6).

    python scripts/fig6.py -o fig6.png [--file steady_reactive.nc] [--up 85.58]
"""
from _figcommon import done, steady_args, steady_dataset

if __name__ == "__main__":
    a = steady_args(__doc__.split("\n\n")[0], "fig6.png", 85.58, inert=False)
    ds = steady_dataset(a, inert=False)
    from meso_ddt.figures import fig6, save
    done(save(fig6(ds), a.output), ds)
