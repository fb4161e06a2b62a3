"""Bulk closures (plug-ins; docs/closures.md).

A closure says how the granular bed stores and dissipates compaction
energy. It is a module with ``NAME``, ``DESCRIPTION``, ``PARAMETERS``
({name: :class:`meso_ddt.spec.Spec`}), ``vector(p)`` (the parameter tuple
for a :class:`meso_ddt.params.Params`), optionally ``check(p)`` (conditions
beyond the ranges), and four ``@njit`` functions of floats and that tuple::

    psi_eq(phi, cp) -> (psi, dpsi)   equilibrium phi - phi_tilde = phi - f(phi),
                                     and its derivative 1 - f'(phi)
    B(psi, cp)      -> B             recoverable energy (J/kg) at psi = phi - phi_tilde
    dB(psi, cp)     -> (B', B'')     its first two derivatives (J/kg)
    psi_max(cp)     -> psi           lock-up bound (B' -> inf), math.inf if none

Everything else follows (:mod:`meso_ddt.material`, one definition each):
``f = phi - psi_eq``, ``beta = rho_s phi B'(phi - phi_tilde)`` (so Eq. 6,
``dB = beta/rho dpsi``, holds by construction), ``beta_eq`` on the
equilibrium branch, and the derivatives the source step needs. At
registration every closure must pass the constraints of docs/closures.md
(:func:`meso_ddt.plugin_checks.check_closure`): ``f(phi0) = phi0``,
``f <= phi``, ``f' >= 0``, ``B' >= 0``, ``B'`` the derivative of ``B``
(that is ``beta = rho_s phi dB/dpsi``), ``psi_eq < psi_max``.

Built in: ``A`` (:mod:`.a`), ``B`` (:mod:`.b`). Register others with
:func:`meso_ddt.plugins.register_closure` or the entry-point group
``meso_ddt.closures``.
"""
