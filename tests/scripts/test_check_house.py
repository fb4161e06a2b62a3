"""scripts/check_house.py, the AST measure of the house limits (issue 25),
tested on a small synthetic package built in tmp_path: a kernel of 13
parameters, a module of 501 lines, a two-module import cycle at module
level and one through a function-level import. Each limit is checked both
ways (broken, and just kept: 12 parameters, 500 lines)."""
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "check_house.py"


@pytest.fixture(scope="module")
def ch():
    spec = importlib.util.spec_from_file_location("check_house", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _args(n):
    return ", ".join(f"a{i}" for i in range(n))


def write_pkg(root: Path, broken: bool) -> Path:
    """A package 'pkg' breaking every limit (broken) or keeping each just."""
    pkg = root / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    n = 13 if broken else 12
    (pkg / "kern.py").write_text(
        "import numba\nfrom numba import vectorize\nfrom . import _numba as nb\n"
        "from ._numba import njit\n\n"
        # n parameters: n - 3 positional, *rest, one keyword-only, **kw
        f"@njit(cache=True)\ndef k_call({_args(n - 3)}, *rest, kw_only, **kw):\n    return 0\n\n"
        f"@nb.njit\ndef k_attr(*args):\n    return 0\n\n"
        f"@numba.vectorize(['f8(f8)'])\ndef k_vec(x):\n    return x\n\n"
        f"def not_a_kernel({_args(20)}):\n    return 0\n")
    (pkg / "_numba.py").write_text("def njit(*a, **k):\n    pass\n")
    (pkg / "long.py").write_text("x = 1\n" * (501 if broken else 500))
    # a <-> b at module level (absolute import one way, relative the other)
    # when broken; when not, the way back is inside a function
    (pkg / "sub" / "a.py").write_text("from pkg.sub import b\n")
    back = "from . import a\n" if broken else "def f():\n    from . import a\n"
    (pkg / "sub" / "b.py").write_text(back)
    # c -> d at module level, d ~> c in a function: reported, never counted
    (pkg / "c.py").write_text("import pkg.d\n")
    (pkg / "d.py").write_text("def g():\n    from .c import g\n")
    # a type-checking import makes no edge
    (pkg / "e.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                              "    from .f import X\n")
    (pkg / "f.py").write_text("from .e import TYPE_CHECKING\n")
    return pkg


def test_broken_package_reported(ch, tmp_path):
    r = ch.check(write_pkg(tmp_path, broken=True))
    assert not r["ok"]
    assert r["kernels"] == 3                       # njit(...), nb.njit, numba.vectorize
    assert [(k["kernel"], k["params"]) for k in r["long_kernels"]] == [("k_call", 13)]
    assert [(m["module"], m["lines"]) for m in r["long_modules"]] == [("pkg.long", 501)]
    cyc = {(c["kind"], tuple(c["cycle"])) for c in r["cycles"]}
    assert cyc == {("module-level", ("pkg.sub.a", "pkg.sub.b", "pkg.sub.a")),
                   ("function-level", ("pkg.c", "pkg.d", "pkg.c"))}
    fl = next(c for c in r["cycles"] if c["kind"] == "function-level")
    assert fl["edges"] == ["module", "function"]


def test_kept_limits_pass(ch, tmp_path):
    r = ch.check(write_pkg(tmp_path, broken=False))
    assert r["long_kernels"] == [] and r["long_modules"] == []
    assert {c["kind"] for c in r["cycles"]} == {"function-level"}
    assert r["ok"]


@pytest.mark.parametrize("broken", [True, False])
def test_exit_status_and_json(tmp_path, broken):
    pkg = write_pkg(tmp_path, broken)
    p = subprocess.run([sys.executable, str(SCRIPT), str(pkg), "--json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == (1 if broken else 0), p.stderr
    assert json.loads(p.stdout)["ok"] is not broken
    t = subprocess.run([sys.executable, str(SCRIPT), str(pkg)],
                       capture_output=True, text=True, timeout=60)
    assert t.returncode == p.returncode
    assert ("LIMITS BROKEN" in t.stdout) is broken
    if broken:
        assert "k_call" in t.stdout and "pkg/long.py" in t.stdout
        assert "pkg.sub.a -> pkg.sub.b -> pkg.sub.a" in t.stdout


def test_the_package_keeps_the_house_limits(ch):
    """meso_ddt itself: no kernel over 12 parameters, no module over 500
    lines, no module-level import cycle."""
    r = ch.check(SCRIPT.parents[1] / "meso_ddt")
    assert r["long_kernels"] == [], r["long_kernels"]
    assert r["long_modules"] == [], r["long_modules"]
    assert [c for c in r["cycles"] if c["kind"] == "module-level"] == []
