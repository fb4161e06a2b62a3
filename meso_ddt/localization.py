"""Energy localization geometry (paper Sec. 3.2.2, docs/model.md, section 4).

* grain number density ``n = phi / (4/3 pi R^3)`` (Sec. 3.2.1)
* localization sites ``n_c = gamma n / 2 = phi / (4/3 pi r_o^3)``
* sphere radius ``r_o = R (2/gamma)**(1/3)`` (the paper prints the exponent
  with the wrong sign; its 13.76 um for R = 25 um, gamma = 12 uses this one)
* initial centre radius, Eq. 10: ``r_c0 = pi R* P_c / (2 E*)`` with
  ``R* = R/2``, ``E* = E / (2 (1 - nu^2))``, ``P_c = (P_c/Y) Y``
* growth, Eq. 12 integrated exactly:
  ``r_c^3 = r_c0^3 + (r_o^3 / P_Y) * integral(rho_s de_s)``, capped at r_o.
"""
from __future__ import annotations

import math

from .params import Params


def r_o(params: Params) -> float:
    """Localization sphere radius (m)."""
    return params.R * (2.0 / params.gamma) ** (1.0 / 3.0)


def r_c0(params: Params) -> float:
    """Initial localization centre radius, Eq. 10 (m)."""
    R_star = params.R / 2.0
    E_star = params.E / (2.0 * (1.0 - params.nu ** 2))
    P_c = params.Pc_over_Y * params.Y
    return math.pi * R_star * P_c / (2.0 * E_star)


def grain_density(phi, params: Params):
    """Grain number density n (m^-3), Sec. 3.2.1."""
    return phi / (4.0 / 3.0 * math.pi * params.R ** 3)


def site_density(phi, params: Params):
    """Localization site density n_c = gamma n / 2 (m^-3)."""
    return 0.5 * params.gamma * grain_density(phi, params)


def growth_coefficient(params: Params) -> float:
    """``r_o^3 / P_Y`` (m^3 / Pa): d(r_c^3) = this * rho_s * de_s (Eq. 12)."""
    return r_o(params) ** 3 / params.P_Y


def check_geometry(params: Params) -> list[str]:
    """Messages for geometries the model cannot represent."""
    errors = []
    if r_c0(params) >= r_o(params):
        errors.append(
            f"Pc_over_Y = {params.Pc_over_Y!r} gives r_c0 = {r_c0(params):.3g} m >= r_o = "
            f"{r_o(params):.3g} m: the localization centre must start inside the sphere")
    return errors
