#!/usr/bin/env python
"""Paper Fig. 5: heating and reaction in the hot-spot sphere of reactive HMX
just below the ignition threshold: T_hat(xi, r), lam_hat(xi, r), hot-spot
mass fraction.

The paper draws 85.6 m/s, just below its threshold (85.6 no, 85.7 yes). Our
threshold is 85.59 m/s (N = 100), so 85.6 ignites here; the default speed
85.58 m/s is the same distance below our threshold. Use --up to change it.

    python scripts/fig5.py -o fig5.png [--file steady_reactive.nc] [--up 85.58]
"""
from _figcommon import done, steady_args, steady_dataset

if __name__ == "__main__":
    a = steady_args(__doc__.split("\n\n")[0], "fig5.png", 85.58, inert=False)
    ds = steady_dataset(a, inert=False)
    from meso_ddt.figures import fig5, save
    done(save(fig5(ds), a.output), ds)
