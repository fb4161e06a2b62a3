"""Bit-for-bit regression against the reference files of ``tests/data``
(issue 11): every variable of every group equal, and every attribute that
does not depend on the machine or the clock (``reference_cases.VOLATILE``;
a long_name sentence moved verbatim to the comment, ``MOVED_TO_COMMENT``).
The files were written by ``python tests/reference_cases.py`` before the
redesign; see that module for the cases."""
from __future__ import annotations

import os

import numpy as np
import pytest

import reference_cases as rc



def _compute(name, tmp):
    from meso_ddt.output import write_netcdf
    if name.startswith("steady_"):
        ds = dict(rc.steady_cases())[name]
        return write_netcdf(ds, os.path.join(tmp, f"{name}.nc"))
    if name == "threshold":
        return write_netcdf(rc.threshold_case(), os.path.join(tmp, "threshold.nc"))
    if name == "sweep":
        return rc.sweep_case(tmp)
    if name == "restart":
        return rc.restart_case(tmp)
    return rc.transient_case(name, tmp)


CASES = list(rc.NAMES)


def _same_attrs(a: dict, b: dict, where: str):
    if "comment" in b and "comment" not in a and a.get(rc.MOVED_TO_COMMENT) == b["comment"]:
        a = dict(a, long_name=b["long_name"], comment=b["comment"])   # the sentence moved, verbatim
    keys = (set(a) | set(b)) - set(rc.VOLATILE)
    for k in sorted(keys):
        if k in rc.ADDED and k not in a and where in ("/", "."):
            a = dict(a, **{k: rc.ADDED[k]})      # a reference file older than the attribute
        assert k in a and k in b, f"{where}: attribute {k!r} only in one file"
        va, vb = a[k], b[k]
        if k in rc.REWORDED and va == rc.REWORDED[k][0]:
            va = rc.REWORDED[k][1]                  # a reference file older than the wording
        if isinstance(va, (float, np.floating)) and np.isnan(va):
            assert isinstance(vb, (float, np.floating)) and np.isnan(vb), f"{where}: {k}"
        else:
            assert np.array_equal(np.asarray(va), np.asarray(vb)), f"{where}: {k}: {va!r} != {vb!r}"


@pytest.mark.parametrize("name", CASES)
def test_bit_for_bit(name, tmp_path):
    ref = rc.open_case(os.path.join(rc.DATA, f"ref_{name}.nc"))
    new = rc.open_case(_compute(name, str(tmp_path)))
    assert sorted(ref) == sorted(new)
    for group in ref:
        a, b = ref[group], new[group]
        assert sorted(a.variables) == sorted(b.variables), group
        for v in a.variables:
            va, vb = a[v].values, b[v].values
            assert va.shape == vb.shape, f"{group}/{v}"
            if va.dtype.kind in "fc":
                np.testing.assert_array_equal(va, vb, err_msg=f"{group}/{v}")
            else:
                assert list(va.ravel()) == list(vb.ravel()), f"{group}/{v}"
            _same_attrs(a[v].attrs, b[v].attrs, f"{group}/{v}")
        _same_attrs(a.attrs, b.attrs, group or "/")
