"""MESO_DDT_NUMBA_CACHE=0 switches Numba's on-disk cache off."""
import os
import subprocess
import sys

import pytest

CODE = """
import meso_ddt.sphere.linalg as la, meso_ddt.sphere as sp
print(la.thomas._cache.__class__.__name__, sp.advance_spheres._cache.__class__.__name__)
"""


def _run(value):
    env = dict(os.environ)
    if value is None:
        env.pop("MESO_DDT_NUMBA_CACHE", None)
    else:
        env["MESO_DDT_NUMBA_CACHE"] = value
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_cache_on_by_default_and_off_by_env():
    assert _run(None) == ["FunctionCache", "FunctionCache"]
    assert _run("0") == ["NullCache", "NullCache"]
    assert _run("off") == ["NullCache", "NullCache"]


WARM = """
from numba.core import event
from meso_ddt.params import DEFAULT
from meso_ddt.steady.solver import warm
rec = event.RecordingListener()
with event.install_listener("numba:compile", rec):
    warm(DEFAULT)
print(sum(1 for _, ev in rec.buffer if ev.is_start))
"""


def test_second_process_compiles_nothing():
    """Issue 12 section 5: what one process compiled (the steady kernels,
    with the Python twins of those called from Python), the next loads from
    the on-disk cache: no compile event at all."""
    env = dict(os.environ)
    if not _cache_on(env):
        pytest.skip(f"MESO_DDT_NUMBA_CACHE={env['MESO_DDT_NUMBA_CACHE']!r}: the on-disk cache is off "
                    "here, so there is nothing to load in a second process")
    counts = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", WARM], capture_output=True, text=True, env=env, timeout=900)
        assert r.returncode == 0, r.stderr
        counts.append(int(r.stdout.split()[-1]))
    assert counts[1] == 0, counts


def _cache_on(env):
    return env.get("MESO_DDT_NUMBA_CACHE", "1").strip().lower() not in ("0", "off", "false", "no")


def test_kernel_called_from_python_and_from_kernels():
    """A kernel compiled for kernels has no Python wrapper; a Python call
    goes to its twin, which gives the same result."""
    import numpy as np
    from meso_ddt._numba import Kernel
    from meso_ddt.sphere import linalg as la
    assert isinstance(la.thomas, Kernel)
    n = 7
    lo, up = np.full(n, -1.0), np.full(n, -1.0)
    di = np.full(n, 4.0)
    rhs = np.arange(1.0, n + 1)
    x, cp = np.empty(n), np.empty(n)
    la.thomas(lo, di, up, rhs, x, cp)
    A = np.diag(di) + np.diag(lo[1:], -1) + np.diag(up[:-1], 1)
    assert np.allclose(A @ x, rhs)
    assert la.thomas.py_twin.signatures
