"""The health check stops a run on each kind of unphysical state, each with
its own message naming the field, value, cell, time and step, and keeps the
frames written before it (issue 12 §4; NaN is tested in test_reliability)."""
import numpy as np
import pytest
import xarray as xr

from meso_ddt.cli import main
from meso_ddt.transient import tuberun
from meso_ddt.transient.schemes import SCHEMES

from helpers import SMALL_COUPLED

CONFIG = SMALL_COUPLED.format(t_end=2e-6)

T_POISON = 6e-7          # after the frame at 0.5 us: frames 0, 0.25, 0.5 us are good


def _poison_phi(sph, b):
    b.phi[7] = 1.2                       # compacted beyond full density


def _poison_phi_tilde(sph, b):
    b.phi_tilde[4] = -0.1


def _poison_T(sph, b):
    # bulk thermal energy below -c_v T0: T = T0 + e_th/c_v < 0 in cell 9
    b.E[9] -= 1e7


def _poison_T_hat(sph, b):
    sph.T[3, 5] = -1.0


CASES = {
    "phi": (_poison_phi, "phi = 1.2 in cell 7", "allowed: finite, > 0, < 1"),
    "phi_tilde": (_poison_phi_tilde, "phi_tilde = -0.1 in cell 4", "allowed: finite, > 0, < 1"),
    "T": (_poison_T, "T = -", "allowed: finite, > 0)"),
    "T_hat": (_poison_T_hat, "T_hat = -1.0 in cell 3", "allowed: finite, > 0)"),
}


# a negative bulk temperature would first fail the sphere step (its thermal
# energy goes negative), so T is poisoned in a bulk-only run
BULK_ONLY = {"T"}


def _poisoning(orig, poison, bulk=None):
    """``orig`` (a bulk's advance or the spheres' advance) followed by
    ``poison`` after every chunk past T_POISON: a state that stays bad (the
    spheres are checked in full at frame times only). ``bulk``: the run's
    bulk, for the spheres' advance (None: ``orig`` is the bulk's)."""
    def advance(self, *args):
        out = orig(self, *args)
        b = self if bulk is None else bulk
        if b.t > T_POISON:
            poison(None if bulk is None else self, b)
        return out
    return advance


def _poisoned(monkeypatch, run, poison, bulk_only):
    """Poison ``run`` through the advance method of its own bulk scheme
    (explicit or implicit) or of its spheres."""
    obj = run.bulk if bulk_only else run.spheres
    monkeypatch.setattr(type(obj), "advance", _poisoning(type(obj).advance, poison,
                                                         None if bulk_only else run.bulk))


def _config(tmp_path, bulk_only, scheme=None):
    text = CONFIG.replace("[spheres]\n", "[spheres]\nenabled = false\n") if bulk_only else CONFIG
    if scheme:
        text = text.replace("[run]\n", f"[run]\nscheme = {scheme!r}\n")
    cfg = tmp_path / "h.toml"
    cfg.write_text(text)
    return str(cfg)


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
@pytest.mark.parametrize("name", sorted(CASES))
def test_each_unphysical_state_stops_the_run_with_its_message(tmp_path, monkeypatch, name, scheme):
    poison, head, allowed = CASES[name]
    out = str(tmp_path / "h.nc")
    run = tuberun.TubeRun(_config(tmp_path, name in BULK_ONLY, scheme), output=out, keep_frames=False)
    assert run.cfg.scheme == scheme
    _poisoned(monkeypatch, run, poison, name in BULK_ONLY)
    with pytest.raises(tuberun.HealthError) as e:
        run.run()
    msg = str(e.value)
    assert msg.startswith(head), msg
    assert allowed in msg and " at t = " in msg and ", step " in msg
    assert msg.endswith("the run stopped; the last good frame is kept")
    t_bad = float(msg.split(" at t = ")[1].split(" s,")[0])
    assert t_bad > T_POISON
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] >= 3 and float(ds.t_frame[-1]) <= t_bad
        assert np.all(ds.phi.values < 1.0) and np.all(ds.T.values > 0.0)
        assert "HealthError" in ds.attrs["status"]


def test_the_cli_reports_a_health_stop_in_one_line_exit_1(tmp_path, monkeypatch, capsys):
    orig = tuberun.TubeRun._health

    def poisoned_health(self, full=True):      # the chunk's state, poisoned before its check
        if self.bulk.t > T_POISON:
            _poison_phi(self.spheres, self.bulk)
        return orig(self, full)
    monkeypatch.setattr(tuberun.TubeRun, "_health", poisoned_health)
    assert main(["run", _config(tmp_path, False), "-q", "-o", str(tmp_path / "h.nc")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "phi = 1.2 in cell 7" in err[0], err
