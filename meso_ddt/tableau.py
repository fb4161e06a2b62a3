"""The time integrators' coefficients, one definition each.

TR-BDF2 (Bank et al. 1985; Hosea & Shampine 1996), the method of the bulk
(:mod:`meso_ddt.transient.implicit`), of the hot-spot spheres
(:mod:`meso_ddt.sphere.stage`) and of the steady solver's particle path: a
trapezoidal stage to ``t + gamma h``, then BDF2 to ``t + h``. In Butcher
form (``F_0 = F(y^n)``, ``F_k = F(Y_k)``)::

    Y_1     = y^n + h (d F_0 + d F_1)                 c_1 = gamma
    y^{n+1} = y^n + h (w F_0 + w F_1 + d F_2)         c_2 = 1

with ``gamma = 2 - sqrt 2``, ``d = gamma/2 = 1 - 1/sqrt 2``, ``w = sqrt 2/4``
(``2 w + d = 1``). It is L-stable and stiffly accurate (the last stage is
the step), second order; ``h (e_0 F_0 + e_1 F_1 + e_2 F_2)`` is the
embedded error estimate (a third-order reference). Each stage weighs the
earlier stages' rates equally (``d``; ``w, w``), so a stage's explicit part
is one weight, :attr:`TRBDF2.a_exp`, times their sum. In the BDF2 form of
the second stage (the sphere's), ``Y_2 = w_star Y_1 - w_n y^n + d h F_2``.

SDIRK2 (Alexander 1977), the explicit scheme's compaction source step
(:mod:`meso_ddt.transient.relaxation`): two stages with the diagonal
``d = 1 - 1/sqrt 2``, ``Y_1 = y^n + d h F_1``,
``y^{n+1} = y^n + h ((1 - d) F_1 + d F_2)``; L-stable, stiffly accurate,
second order.

The kernels import the plain floats and tuples below (Numba freezes them
at compile time).
"""
from __future__ import annotations

import math
from typing import NamedTuple

SQRT2 = math.sqrt(2.0)


class TRBDF2(NamedTuple):
    """TR-BDF2's coefficients (see the module docstring)."""
    gamma: float        # stage fraction: the first stage ends at t + gamma h
    d: float            # diagonal (implicit) coefficient of both stages, gamma/2
    c: tuple            # stage times over h: (0, gamma, 1)
    a_exp: tuple        # per stage, the one weight of the earlier stages' rates: (0, d, w)
    e: tuple            # embedded error estimate h (e_0 F_0 + e_1 F_1 + e_2 F_2)
    w_star: float       # BDF2 form: weight of Y_1
    w_n: float          # BDF2 form: weight of y^n (subtracted)

    @property
    def w(self) -> float:
        """The weight of F_0 and F_1 in the second stage (and the step), a_exp[2]."""
        return self.a_exp[2]


class SDIRK2Tableau(NamedTuple):
    """Alexander's two-stage SDIRK2 (see the module docstring)."""
    d: float            # diagonal coefficient of both stages


_GAMMA = 2.0 - SQRT2
_D = 1.0 - 1.0 / SQRT2
_W = SQRT2 / 4.0
TR_BDF2 = TRBDF2(gamma=_GAMMA, d=_D, c=(0.0, _GAMMA, 1.0), a_exp=(0.0, _D, _W),
                 e=((SQRT2 - 1.0) / 3.0, -1.0 / 3.0, (2.0 - SQRT2) / 3.0),
                 w_star=1.0 / (_GAMMA * (2.0 - _GAMMA)),
                 w_n=(1.0 - _GAMMA) ** 2 / (_GAMMA * (2.0 - _GAMMA)))
SDIRK2 = SDIRK2Tableau(d=1.0 - 1.0 / SQRT2)
# the implicit stages of TR-BDF2 (stage 0 is y^n itself)
N_STAGES = 3
