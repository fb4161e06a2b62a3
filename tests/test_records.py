"""The typed ignition record (meso_ddt.records): it encodes to the names
the summary and the file have always used, decodes from them to the same
record, and a run's file gives back the run's own record."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

from meso_ddt.output import RESULTS, VAR_ATTRS, dtype_of, scalars
from meso_ddt.records import (ANYWHERE, BEYOND_FACE, ZONE_NAMES, Ignition, IgnitionRecord, RunRecord, Zone,
                              result_names)

FACE = Ignition(0, 1.0e-7, 1.0e-5, 2.0e-6, "face", 85.6, 2100.0, "foot", 1.2)
FAR = Ignition(30, 9.0e-7, 6.1e-4, 4.0e-4, "start-up", 85.6, 1900.0, "mid-level", 1.05)
ZONES = (Zone("face", 1, math.nan), Zone("start-up", 4, 900.0), Zone("steady-wave", 0, 650.0))


def _record(anywhere=FACE, beyond=FAR, x_startup=None):
    return IgnitionRecord(anywhere, beyond, ZONES, 5, 8.0e-5, 1e-3, 1.2e-6, 1.8e-3, "never", x_startup)


def _same(a, b):
    np.testing.assert_equal(dataclasses.asdict(a), dataclasses.asdict(b))      # NaN equals NaN


@pytest.mark.parametrize("anywhere, beyond", [(FACE, FAR), (FAR, FAR), (FACE, None), (None, None)])
def test_decode_inverts_encode(anywhere, beyond):
    rec = _record(anywhere, beyond, x_startup=None if beyond else 2e-4)
    _same(IgnitionRecord.decode(rec.encode()), rec)
    assert rec.ignited == (beyond is not None)
    assert rec.face_ignited == (anywhere is not None and anywhere.zone == "face")


def test_the_names_users_read():
    """Beyond the face ``ignition_*``, anywhere ``first_ignition_*``; an
    event that did not happen is cell -1, NaN and zone "none"."""
    e = _record(FACE, None).encode()
    assert e["first_ignition_cell"] == 0 and e["first_ignition_zone"] == "face"
    assert e["u_piston_at_first_ignition"] == 85.6 and e["first_ignition_D_local_over_D_steady"] == 1.2
    assert e["ignition_cell"] == -1 and e["ignition_zone"] == "none" and math.isnan(e["ignition_time"])
    assert math.isnan(e["D_local_over_D_steady"]) and e["ignited"] == 0 and e["face_ignited"] == 1
    assert e["n_ignited_startup"] == 4 and e["T_hat_peak_steady"] == 650.0
    assert (ANYWHERE.prefix, BEYOND_FACE.prefix) == ("first_ignition", "ignition")
    assert [z.name for z in ZONES] == list(ZONE_NAMES)


def test_numbers_are_results_with_units_text_is_attributes():
    rec = _record().encode()
    names = result_names()
    assert set(names) <= set(RESULTS["transient"])
    for k, v in rec.items():
        assert (k in names) == (not isinstance(v, str) and k not in ("x_face", "steady_tol", "x_startup")), k
    for k in names:
        units = VAR_ATTRS[k][0]
        assert units, k
        assert np.asarray(rec[k], dtype=dtype_of(k)) == rec[k] or math.isnan(rec[k]), k


def test_run_record_names_of_a_tube_threshold():
    r = RunRecord(85.6, _record(), wall_time=2.0, compile_time=0.5, round=3)
    e = r.encode()
    assert tuple(e) == RunRecord.NAMES
    assert e["ignited"] is True and e["ignition_x0"] == FAR.x0 and e["ignition_zone"] == "start-up"
    assert e["u_piston_at_ignition"] == 85.6 and e["D_local_over_D_steady"] == 1.05 and e["round"] == 3
    assert r.beyond_face is FAR
    none = RunRecord(40.0, _record(FACE, None)).encode()
    assert none["ignited"] is False and none["ignition_zone"] == "none" and math.isnan(none["ignition_time"])


def test_a_runs_file_gives_back_its_record(tmp_path):
    from meso_ddt.transient import TubeRun
    cfg = {"params": {"phi0": 0.655}, "piston": {"u_p": 85.6, "drive": "impulsive"},
           "grid": {"length": 1.0e-3, "dx": 2.0e-5}, "run": {"t_end": 1.0e-6},
           "spheres": {"enabled": True, "N": 20, "substeps": 5, "stop": "never"},
           "output": {"frame_every": 0.5e-6, "profiles": False}}
    out = str(tmp_path / "r.nc")
    run = TubeRun(cfg, output=out)
    mem = run.run()
    rec = run.record
    assert rec.anywhere is not None and rec.n_ignited_cells == sum(z.n_ignited for z in rec.zones) > 0
    with xr.open_dataset(out) as f:
        _same(IgnitionRecord.decode(scalars(f)), rec)
    _same(IgnitionRecord.decode(scalars(mem)), rec)
    _same(IgnitionRecord.decode(run.summary), rec)


def test_a_restart_file_of_the_last_release_gives_its_first_ignition():
    """The log's first ignition anywhere was kept as "first" in restart files."""
    from meso_ddt.transient.zones import IgnitionLog
    log = IgnitionLog(np.array([1e-5, 3e-5]), 2e-5, None, 1000.0, 1e-3, "never", 0.655, 0.66, 0.8,
                      lambda t: 85.6)
    g = {"cell": 0, "time": 1e-7, "x0": 1e-5, "distance": 1e-5, "x": 2e-5, "zone": "face"}
    log.restore({**log.state(), "ign": {"first": g, "beyond_face": None, "n_ignited": 1}})
    assert log.ign == {"anywhere": g, "beyond_face": None, "n_ignited": 1}
    assert log.typed(log.ign["anywhere"]).zone == "face"
