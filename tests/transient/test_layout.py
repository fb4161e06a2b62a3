"""The transient file's layout (meso_ddt.transient.layout): the streamed
file and the in-memory Dataset of the same run are one encoding. Every
variable of either is in the other, with the same dimensions, attributes
and values (the in-memory float32 profiles keep their computed values and
name the storage type in their encoding), and the in-memory Dataset,
written, has the streamed file's storage (types, chunks, compression)."""
from __future__ import annotations

import netCDF4
import numpy as np
import pytest
import xarray as xr

import reference_cases as rc
from meso_ddt.output import write_netcdf
from meso_ddt.transient.layout import FrameLayout


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    from meso_ddt.transient import TubeRun
    cfg = rc._merge(rc.TRANSIENT["coupled_reactive"], run={"t_end": 1.0e-6},
                    output={"frame_every": 0.25e-6, "profile_every": 0.5e-6})
    out = str(tmp_path_factory.mktemp("layout") / "s.nc")
    mem = TubeRun(cfg, output=out).run()
    return out, mem


def test_streamed_and_in_memory_hold_the_same(both):
    out, mem = both
    with xr.open_dataset(out) as f:
        assert sorted(f.variables) == sorted(mem.variables)
        assert set(f.coords) == set(mem.coords) >= {"t_frame", "cell", "x", "t_profile", "r"}
        for v in f.variables:
            a, b = f[v], mem[v]
            assert a.dims == b.dims, v
            assert a.dtype == np.dtype(b.encoding.get("dtype", b.dtype)), v
            if a.dtype == np.float32:              # stored in fewer bits: the file holds the rounding
                assert b.dtype == np.float64, v
                np.testing.assert_array_equal(a.values, b.values.astype(np.float32), err_msg=v)
            else:
                np.testing.assert_array_equal(a.values, b.values, err_msg=v)
            assert set(a.attrs) == set(b.attrs), v
            for k in a.attrs:
                np.testing.assert_array_equal(a.attrs[k], b.attrs[k], err_msg=f"{v}.{k}")
        volatile = {"history"}
        assert set(f.attrs) - volatile == set(mem.attrs) - volatile
        for k in set(f.attrs) - volatile:
            va, vb = f.attrs[k], mem.attrs[k]
            assert va == vb or (vb is None and va == "") or (np.isnan(va) and np.isnan(vb)), k


def test_in_memory_dataset_written_has_the_streamed_storage(both, tmp_path):
    out, mem = both
    again = write_netcdf(mem, str(tmp_path / "m.nc"))
    with netCDF4.Dataset(out) as a, netCDF4.Dataset(again) as b:
        n_r = len(a.dimensions["r"])
        layout = FrameLayout(len(a.dimensions["cell"]), tuple(
            v for v in a.variables if a[v].dimensions == ("t_frame", "cell")), n_r)
        assert a.dimensions["t_frame"].isunlimited()
        for v in layout.variables():
            for nc in (a, b):
                var = nc[v.name]
                assert var.dtype == np.dtype(v.dtype) and var.dimensions == v.dims, v.name
                filt = var.filters()
                assert bool(filt["zlib"]) == v.compress and bool(filt["shuffle"]) == v.compress, v.name
                if v.chunks is not None:
                    assert tuple(var.chunking()) == v.chunks, v.name
                if v.coord:
                    assert "_FillValue" not in var.ncattrs(), v.name
