"""Solid equations of state (plug-ins; docs/solids.md).

A solid is a module with ``NAME``, ``DESCRIPTION``, ``COMPRESSIBLE``
(True if it has a cold curve, which the transient solver needs),
``PARAMETERS`` ({name: :class:`meso_ddt.spec.Spec`}), ``vector(p)`` (the
parameter tuple for a :class:`meso_ddt.params.Params`), optionally
``resolve(values, core)`` (derived defaults) and ``check(p)``, and two
``@njit`` functions of floats and the parameter tuple::

    state(rho_s, ep)  -> (P_s, c2)      solid pressure (Pa), dP_s/drho_s (m2 s-2)
    e_cold(rho_s, ep) -> e              cold energy (J/kg), zero at rho_s0

with ``de_cold/drho_s = P_s/rho_s**2``. Built in: ``incompressible``,
``murnaghan``. Register others with :func:`meso_ddt.plugins.register_solid`
or the entry-point group ``meso_ddt.solids``.
"""
