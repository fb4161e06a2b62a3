"""The bulk-scheme interface (meso_ddt.transient.bulk, .schemes): the
registry is what [run] scheme accepts, every scheme implements the
interface, the spheres layer imports no scheme, and the stage record each
scheme hands the spheres is physical (Eq. 5 dissipation non-decreasing
over the stages, sigma grown by Eq. 12, the thermal energy of the state)."""
import ast
import os

import numpy as np
import pytest

from meso_ddt.transient import config, schemes
from meso_ddt.transient.bulk import BulkState, StageRecord
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.tuberun import initial_bulk

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "meso_ddt", "transient")


def test_the_registry_is_the_configs_choice():
    assert config.SCHEMES == tuple(schemes.SCHEMES)
    for name in schemes.SCHEMES:
        cls = schemes.scheme_class(name)
        assert issubclass(cls, BulkState) and cls.name == name
        for meth in ("for_run", "advance", "step", "check", "stats", "describe"):
            assert callable(getattr(cls, meth)), (name, meth)


def test_the_spheres_import_no_bulk_scheme():
    """spheres.py reads the stage record only: no import of a scheme's
    module, of the registry or of the run object."""
    tree = ast.parse(open(os.path.join(ROOT, "spheres.py")).read())
    mods = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom):
            mods.add(("." * n.level) + (n.module or ""))
        elif isinstance(n, ast.Import):
            mods.update(a.name for a in n.names)
    banned = {".stepper", ".implicit", ".schemes", ".tuberun", ".hydro", ".relaxation"}
    assert not mods & banned, mods & banned
    assert not any("implicit" in m or "stepper" in m for m in mods), mods


def _bulk(scheme):
    cfg = config_from_dict({"piston": {"u_p": 85.6, "drive": "impulsive"}, "grid": {"length": 1e-3, "dx": 2e-5},
                            "run": {"scheme": scheme}, "spheres": {"substeps": 5}})
    return cfg, initial_bulk(cfg)


@pytest.mark.parametrize("scheme", sorted(schemes.SCHEMES))
def test_stage_record_is_physical(scheme):
    """After the compaction wave has entered the bed: one sphere step's
    record has de[0] = 0 <= de[1] <= de[2] (Eq. 5 is >= 0; to round-off), sigma at the
    stage ends non-decreasing from the cells' sigma before to their sigma
    after, e_th the bulk's thermal energy after, and a positive length;
    the implicit scheme's stages are exact: sigma grows over each stage by
    Eq. 12 with the stage's mean rho_s, and de[2] is the step's dissipation."""
    cfg, b = _bulk(scheme)
    b.advance(2e-7)
    sigma_before = b.sigma.copy()
    rec = b.step(1.0)
    assert isinstance(rec, StageRecord) and rec.h > 0.0 and rec.t == b.t
    assert np.all(rec.de[0] == 0.0)
    # the explicit source step's dissipation is a difference of stored
    # energies (~1e5 J/kg): round-off of a cell at rest is ~1e-24 either way
    eps = 1e-12 * rec.de[2].max()
    assert np.all(rec.de[1] >= -eps) and np.all(rec.de[2] >= rec.de[1] - eps)
    assert rec.de[2].max() > 0.0                                   # the wave dissipates
    assert np.array_equal(rec.sigma[0], sigma_before) and np.array_equal(rec.sigma[2], b.sigma)
    assert np.all(np.diff(rec.sigma, axis=0) >= 0.0)
    assert np.allclose(rec.e_th, b.thermal_energy(), rtol=0, atol=1e-9 * np.abs(rec.e_th).max())
    if scheme == "implicit":
        P_Y = cfg.params.P_Y
        rs = rec.rho_s
        grow = 0.5 * (rs[:-1] + rs[1:]) * np.diff(rec.de, axis=0) / P_Y
        assert np.allclose(np.diff(rec.sigma, axis=0), grow, rtol=1e-12, atol=1e-18)
        assert np.array_equal(rec.de[2], b.de_step)
        assert np.all(np.isfinite(rs)) and np.array_equal(rs[2], b.rho_s)
