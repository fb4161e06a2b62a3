"""MESO_DDT_NUMBA_CACHE=0 switches Numba's on-disk cache off."""
import os
import subprocess
import sys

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
