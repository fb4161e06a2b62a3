"""Whole-config validation (`meso-ddt validate`, `meso-ddt run`): every
violation at once, one line each with its TOML line, exit 2, never a
traceback; random configs are either accepted (and run) or refused."""
import math

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings, strategies as st

from meso_ddt.cli import main

BASE = {
    "params": {"phi0": 0.655, "gamma": 12.0},
    "piston": {"u_p": 85.6, "drive": "ramp", "t_ramp": 2e-6},
    "grid": {"length": 1.0e-3, "dx": 1.0e-4},
    "run": {"t_end": 2e-7, "cfl": 0.8, "order": 2},
    "spheres": {"N": 20, "substeps": 5, "inert": False, "T_cut": 1500.0, "stop": "never"},
    "output": {"frame_every": 1e-7, "cell_stride": 1, "profiles": True},
}

BAD = """[params]
phi0 = 1.3
gama = 3

[piston]
u_p = -4
drive = "jerk"

[run]
cfll = 0.5
cfl = 2.0
"""


def test_every_violation_with_its_line(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(BAD)
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    expect = {"params.phi0 = 1.3": 2, "unknown parameter 'gama'": 3, "piston.u_p = -4": 6,
              "piston.drive = 'jerk'": 7, "unknown key run.cfll": 10, "run.cfl = 2.0": 11}
    assert len(err) == len(expect)
    for needle, line in expect.items():
        hit = [e for e in err if needle in e]
        assert len(hit) == 1 and f"{f}:{line}: " in hit[0], (needle, err)


def test_a_top_level_key_is_reported_as_misplaced_with_its_line(tmp_path, capsys):
    f = tmp_path / "top.toml"
    f.write_text('phi0 = "loose"\n[piston]\nu_p = 80.0\n')
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:1: phi0 = 'loose' is a key outside any [section]: put it under [params]" in err


def test_valid_reference_config(capsys):
    assert main(["validate", "runs/hmx_piston_85p6.toml"]) == 0
    assert "valid" in capsys.readouterr().out


def test_broken_toml_and_missing_file(tmp_path, capsys):
    f = tmp_path / "broken.toml"
    f.write_text("[grid\nx = 1\n")
    assert main(["validate", str(f)]) == 2
    assert main(["validate", str(tmp_path / "none.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "not valid TOML" in err[0] and "not found" in err[1]


JUNK = st.one_of(st.text(max_size=5), st.booleans(), st.lists(st.integers(), max_size=2),
                 st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 6, 10 ** 6),
                 st.just(-1.0), st.just(0.0))
KEYS = [(s, k) for s, tab in BASE.items() for k in tab]


UNKNOWN = "zz_unknown"       # no section has a key or a section of this name


@st.composite
def configs(draw):
    doc = {s: dict(t) for s, t in BASE.items()}
    for _ in range(draw(st.integers(1, 3))):
        s, k = draw(st.sampled_from(KEYS))
        if draw(st.booleans()):
            doc[s].pop(k, None)                      # missing value
        else:
            doc[s][k] = draw(JUNK)                   # wrong type or out of range
    where = draw(st.sampled_from([None, None, "section", *BASE]))
    if where == "section":
        doc[UNKNOWN] = {"x": 1.0}                    # an unknown section
    elif where is not None:
        doc[where][UNKNOWN] = draw(JUNK)             # an unknown key in a known section
    return doc


def _cheap(doc):
    """Run accepted configs only when they stay small (cells x steps)."""
    g, r = doc.get("grid", {}), doc.get("run", {})
    length, dx = g.get("length", 0.02), g.get("dx", 1e-5)
    t_end = r.get("t_end")
    return (isinstance(t_end, float) and t_end <= 1e-6 and length / dx <= 100 and length <= 2e-3)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(doc=configs())
def test_random_configs_accepted_or_refused_cleanly(tmp_path, capsys, doc):
    f = tmp_path / "c.toml"
    f.write_text(tomli_w.dumps(doc))
    rc = main(["validate", str(f)])
    out = capsys.readouterr()
    assert rc in (0, 2)
    if UNKNOWN in f.read_text():
        assert rc == 2 and UNKNOWN in out.err, out.err
    if rc == 2:
        lines = out.err.strip().splitlines()
        assert lines and all(l.startswith("meso-ddt: error: ") for l in lines)
        assert "Traceback" not in out.err
    elif _cheap(doc):
        out_nc = tmp_path / f"o{abs(hash(f.read_text()))}.nc"
        assert main(["run", str(f), "-q", "-o", str(out_nc)]) == 0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(phi0=st.floats(0.3, 0.8), u_p=st.floats(5.0, 300.0), cfl=st.floats(0.05, 1.0),
       dx=st.floats(2e-5, 2e-4), order=st.sampled_from([1, 2]))
def test_valid_configs_are_never_refused(tmp_path, capsys, phi0, u_p, cfl, dx, order):
    doc = {s: dict(t) for s, t in BASE.items()}
    doc["params"]["phi0"] = phi0
    doc["piston"]["u_p"] = u_p
    doc["run"].update(cfl=cfl, order=order)
    doc["grid"]["dx"] = dx
    f = tmp_path / "v.toml"
    f.write_text(tomli_w.dumps(doc))
    rc = main(["validate", str(f)])
    assert rc == 0, capsys.readouterr().err


def test_inconsistent_settings_are_reported_with_the_rest(capsys):
    rc = main(["validate", "runs/hmx_piston_85p6.toml", "--set", "output.cell_stride=5000",
               "--set", "run.cfl=3"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 2
    assert any("output.cell_stride = 5000" in e and "number of cells, 2000" in e for e in err)
    assert main(["validate", "runs/hmx_piston_85p6.toml", "--set", "grid.dx=0.5"]) == 2
    assert "grid.dx = 0.5 is out of range: must be <= length/4" in capsys.readouterr().err
