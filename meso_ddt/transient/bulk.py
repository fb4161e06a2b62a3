"""The bulk of a tube run, whatever its scheme: the state object and the
interface every bulk scheme implements (the schemes are registered in
:mod:`~meso_ddt.transient.schemes`).

:class:`BulkState` holds the Lagrangian cells' state ``q`` (named rows of
:mod:`~meso_ddt.transient.state`), the faces ``x_f`` (m), the settings
``s``, the piston drive's table ``piston_table``, the model
(:class:`meso_ddt.model.Model`), the accounts ``acc``, the time ``t`` (s)
and the steps taken. A scheme (a subclass) adds:

* ``advance(t_stop, max_steps)``: the bulk alone, to ``t_stop`` (s) or by
  ``max_steps`` steps; returns the steps taken;
* ``step(t_stop)``: the bulk steps of one hot-spot sphere step (landing on
  ``t_stop``), returning their :class:`StageRecord` (None if no step was
  taken);
* optionally (``DENSE = True``) ``at(t)``: a :class:`BulkState` at a time
  ``t`` inside the last accepted step (its dense output), so that the run
  loop writes frames without clipping the steps to them;
* ``stats()``: its own summary entries; the class method
  ``describe(summary)``: its part of the run's one-line summary; ``check()``: raise
  :class:`SolverFailure` after a failed step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._numba import njit
from ..material import B, e_cold, rho_s_of
from . import state as st
from .state import ACC_FAIL_CELL, E, N_Q, PHI, PHI_TILDE, U, V, row_length


class SolverFailure(RuntimeError):
    """A solver could not go on (Newton failed); the run stops."""


@njit(cache=True, inline="always")
def thermal_energy_of(m, V_i, u_i, E_i, phi_i, phi_tilde_i):
    """Bulk thermal energy ``e_th = E - u^2/2 - e_cold(rho_s) - B(phi -
    phi_tilde)`` (J/kg) of one cell (Eq. 6; the one definition, for every
    scheme, the spheres and the output)."""
    return E_i - 0.5 * u_i * u_i - e_cold(m, rho_s_of(phi_i, V_i)) - B(m, phi_i, phi_tilde_i)


@njit(cache=True)
def thermal_energy(q, m, out):
    """Bulk thermal energy (J/kg) per cell of the state ``q``."""
    Vq, u, Eq, phi, phi_tilde = q[V], q[U], q[E], q[PHI], q[PHI_TILDE]
    for i in range(out.shape[0]):
        out[i] = thermal_energy_of(m, Vq[i], u[i], Eq[i], phi[i], phi_tilde[i])


@dataclass
class StageRecord:
    """What the bulk steps of one sphere step hand to the spheres, per cell
    at the ends of the TR-BDF2 stages ``k = 0, 1, 2`` (times ``t0 + c_k h``,
    ``c = (0, gamma, 1)``, :data:`meso_ddt.tableau.TR_BDF2`):

    * ``de[k]``: the Eq. 5 dissipation since ``t0`` (J/kg; ``de[0] = 0``);
    * ``sigma[k]``: ``(r_c/r_o)^3``, grown by Eq. 12;
    * ``rho_s[k]``: the solid density (kg/m3), NaN where the scheme does
      not produce it;
    * ``e_th``: the bulk thermal energy at ``t`` (J/kg).

    ``t0``, ``t``: the start and end (s); shapes ``(3, n_cells)`` and
    ``(n_cells,)``."""
    t0: float
    t: float
    de: np.ndarray
    sigma: np.ndarray
    rho_s: np.ndarray
    e_th: np.ndarray

    @property
    def h(self) -> float:
        """Length of the record (s)."""
        return self.t - self.t0


# rows of q that read as attributes of a bulk
ROWS = {"V": st.V, "u": st.U, "E": st.E, "phi": st.PHI, "phi_tilde": st.PHI_TILDE, "sigma": st.SIGMA,
        "e_diss": st.E_DISS, "e_num": st.E_NUM, "de_step": st.DE_STEP}


class BulkState:
    """The bulk state and its diagnostics (see the module docstring).

    Rows of ``q`` read as attributes (``b.V``, ``b.phi``, ``b.e_diss``, ...,
    views of the first ``b.n`` entries; the rows are padded,
    :func:`~meso_ddt.transient.state.row_length`)."""

    name = "?"          # the scheme's name in [run] scheme
    CHUNK = 1           # steps per advance() call of a bulk-only run loop
    DENSE = False       # True: at(t) interpolates inside the last step, and frames do not clip steps
    N_ACC = st.N_ACC

    def __init__(self, q, x_f, s, model, piston_table=None):
        self.x_f = np.ascontiguousarray(x_f, dtype=np.float64)
        n = self.x_f.size - 1
        self.q = np.zeros((N_Q, row_length(n)))
        self.q[:, :n] = q
        self.s = np.ascontiguousarray(s, dtype=np.float64)
        self.piston_table = (np.zeros((2, 2)) if piston_table is None
                             else np.ascontiguousarray(piston_table, dtype=np.float64))
        self.model = model
        self.n = n
        self.acc = np.zeros(self.N_ACC)
        self.acc[ACC_FAIL_CELL] = -1.0
        self.t = 0.0
        self.steps = 0

    @classmethod
    def of(cls, V, u, E, phi, phi_tilde, x_faces, model, sigma=0.0, piston_table=None, options=None, **settings):
        """A bulk from its fields (arrays, SI), the settings keywords of
        :func:`~meso_ddt.transient.state.make_settings` and the scheme's
        ``options``."""
        n = np.size(V)
        q = np.zeros((N_Q, n))
        for row, a in ((st.V, V), (st.U, u), (st.E, E), (st.PHI, phi), (st.PHI_TILDE, phi_tilde),
                       (st.SIGMA, sigma)):
            q[row] = a
        return cls(q, x_faces, st.make_settings(**settings), model, piston_table, **({} if options is None else
                                                                             {"options": options}))

    @classmethod
    def from_state(cls, b, options=None):
        """A bulk of this scheme with (a copy of) the state, settings, drive
        table and model of the bulk ``b``."""
        kw = {} if options is None else {"options": options}
        return cls(b.q[:, : b.n], b.x_f, b.s, b.model, b.piston_table, **kw)

    def __getattr__(self, name):
        row = ROWS.get(name)
        if row is None or name.startswith("__"):
            raise AttributeError(name)
        return self.__dict__["q"][row, : self.__dict__["n"]]

    def thermal_energy(self, out=None):
        """Bulk thermal energy per cell (J/kg), into ``out`` if given."""
        out = np.empty(self.n) if out is None else out
        thermal_energy(self.q, self.model.m, out)
        return out

    def stats(self) -> dict:
        """The scheme's own summary entries (none by default)."""
        return {}

    @classmethod
    def describe(cls, summary: dict) -> str:
        """The scheme's part of the one-line run summary (after its name),
        from the run's summary (which holds :meth:`stats`)."""
        return ""

    @property
    def dm(self):
        return float(self.s[st.S_DM])

    # diagnostics -------------------------------------------------------
    @property
    def x(self):
        """Cell-centre positions (m)."""
        return 0.5 * (self.x_f[:-1] + self.x_f[1:])

    @property
    def rho(self):
        return 1.0 / self.V

    @property
    def rho_s(self):
        return 1.0 / (self.phi * self.V)

    def P_s(self):
        """Solid pressure per cell (Pa)."""
        return self.model.P_s(self.rho_s)

    def e_cold(self):
        """Cold energy per cell (J/kg)."""
        return self.model.e_cold(self.rho_s)

    def momentum(self):
        """Total momentum per unit area (Pa s)."""
        return float(np.sum(self.u) * self.dm)

    def energy(self):
        """Total energy per unit area (J m-2)."""
        return float(np.sum(self.E) * self.dm)
