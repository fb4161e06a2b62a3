"""The README's numbers are its commands' (scripts/check_readme.py): the
fast commands run here; the comparison itself is checked on small blocks
that must pass and fail."""
import importlib.util
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "check_readme.py")

spec = importlib.util.spec_from_file_location("check_readme", SCRIPT)
check_readme = importlib.util.module_from_spec(spec)
sys.modules["check_readme"] = check_readme          # its dataclasses look their module up
spec.loader.exec_module(check_readme)


def _doc(tmp_path, quoted, command="echo 'tube threshold      85.566 m/s'", extra=""):
    p = tmp_path / "doc.md"
    p.write_text(f"""# doc

<!-- check fast
$ {command}
threshold is (NUM) m/s  =>  tube threshold\\s+(NUM) m/s{extra}
-->

    {command}

The threshold is {quoted} m/s.
<!-- /check -->
""")
    return str(p)


@pytest.mark.parametrize("quoted,ok", [("85.57", True), ("85.566", True), ("85.6", True),
                                       ("85.58", False), ("85.565", False), ("86", True), ("85.5", False)])
def test_a_number_agrees_at_the_quoted_digits(tmp_path, quoted, ok):
    assert check_readme.main([_doc(tmp_path, quoted)]) == (0 if ok else 1)


def test_a_relative_tolerance_and_the_kth_match(tmp_path):
    assert check_readme.main([_doc(tmp_path, "90", extra=" ~10%")]) == 0
    assert check_readme.main([_doc(tmp_path, "70", extra=" ~10%")]) == 1
    cmd = "echo 'tube threshold 1.0 m/s'; echo 'tube threshold 2.0 m/s'"
    assert check_readme.main([_doc(tmp_path, "2.0", command=cmd, extra=" @2")]) == 0
    assert check_readme.main([_doc(tmp_path, "1.0", command=cmd, extra=" @2")]) == 1


def test_a_failing_command_or_a_missing_number_fails(tmp_path, capsys):
    assert check_readme.main([_doc(tmp_path, "85.57", command="echo nothing")]) == 1
    assert "no match" in capsys.readouterr().err
    assert check_readme.main([_doc(tmp_path, "85.57", command="exit 3")]) == 1
    assert "exited with 3" in capsys.readouterr().err


def test_the_command_checked_is_the_command_shown(tmp_path, capsys):
    p = _doc(tmp_path, "85.57")
    text = open(p).read().replace("    echo 'tube", "    echo 'a tube", 1)
    open(p, "w").write(text)
    assert check_readme.main([p]) == 1
    assert "is not shown" in capsys.readouterr().err


def test_the_readme_has_fast_and_slow_blocks():
    blocks = check_readme.parse(os.path.join(ROOT, "README.md"))
    assert sum(b.fast for b in blocks) >= 3 and sum(not b.fast for b in blocks) >= 3
    assert sum(len(b.expects) for b in blocks) >= 50


def test_the_readmes_fast_commands_print_its_numbers():
    """``scripts/check_readme.py --fast``: the steady solver's and the
    thresholds' numbers of the README (about 25 s on 2 cores, warm)."""
    r = subprocess.run([sys.executable, SCRIPT, "--fast"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "all agree" in r.stdout
