#!/usr/bin/env python
"""Run the README's commands and compare the numbers it quotes.

A block of the README (or of any Markdown file given) that quotes numbers
a command prints is marked by an HTML comment just before it::

    <!-- check fast
    $ meso-ddt threshold -o threshold.nc
    `meso-ddt threshold` → (NUM) m/s  =>  threshold: u_p = (NUM) m/s
    -->

* ``check`` or ``check fast``: ``fast`` marks commands that take under
  about 20 s on 2 cores with a warm Numba cache; ``--fast`` runs only
  those (the test suite does, ``tests/test_readme.py``), the default runs
  every block.
* ``$ COMMAND``: one or more shell commands, run one after the other with
  bash in one scratch directory for the whole check, in which ``runs``,
  ``scripts`` and ``tests`` are the repository's (so ``runs/fig7.toml``
  and ``-o run.nc`` work as in the README, and a block may plot the file
  an earlier one wrote); the repository is first on ``PYTHONPATH``. A
  command that ran already (in an earlier block) is not run again. Each
  command must appear in the block's text, so the command checked is the
  command shown.
* ``QUOTED => PRINTED``: two regular expressions, each with one group.
  ``QUOTED`` is searched in the block's text (from the comment to the next
  ``<!-- check`` or ``<!-- /check -->``), ``PRINTED`` in the commands'
  output (stdout and stderr together). A single expression without
  ``=>`` serves for both (a block that quotes the output verbatim).
  ``NUM`` stands for a number (``-1.5``, ``+7.14e-03``, ``29 511 408``).
  A trailing ``@k`` takes the k-th match in the output (``@2``: the second
  command's line of a block of several).
* A number passes if the printed value rounds to the quoted one at the
  quoted digits (``85.57`` quoted passes for 85.566 printed, fails for
  85.576). A trailing ``~30%`` allows a relative difference instead (wall
  times). A group that is not a number must be equal as text.

Exit code 0 if every number agrees, 1 otherwise (one line per mismatch),
2 for a malformed marker.

    python scripts/check_readme.py            # every block of README.md
    python scripts/check_readme.py --fast     # the fast blocks only
    python scripts/check_readme.py --list     # the blocks and their commands
    python scripts/check_readme.py docs/verification.md
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUM = r"[-+]?(?:\d{1,3}(?: \d{3})+|\d+)(?:\.\d+)?(?:[eE][-+]?\d+)?"
OPEN = re.compile(r"<!--\s*check\b(?P<fast>[ \t]+fast)?[ \t]*\n(?P<body>.*?)-->", re.S)
CLOSE = re.compile(r"<!--\s*/check\s*-->")
LINKED = ("runs", "scripts", "tests")


@dataclasses.dataclass
class Expect:
    quoted: re.Pattern
    printed: re.Pattern
    rel: float | None          # relative tolerance, or None: the quoted digits
    nth: int                   # which match of ``printed`` in the output (1: the first)
    text: str


@dataclasses.dataclass
class Block:
    path: str
    line: int                  # line of the marker
    fast: bool
    commands: list
    expects: list
    text: str                  # the README text the block covers


def _pattern(src, where):
    src = src.strip()
    try:
        pat = re.compile(src.replace("NUM", NUM))
    except re.error as e:
        raise SystemExit(f"{where}: bad regular expression {src!r}: {e}")
    if pat.groups != 1:
        raise SystemExit(f"{where}: {src!r} must have exactly one group, has {pat.groups}")
    return pat


def parse(path: str) -> list[Block]:
    """The check blocks of a Markdown file."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    blocks = []
    for m in OPEN.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        where = f"{os.path.relpath(path)}:{line}"
        start = m.end()
        ends = [x.start() for x in (OPEN.search(text, start), CLOSE.search(text, start)) if x]
        region = text[start:min(ends) if ends else len(text)]
        commands, expects = [], []
        for raw in m.group("body").splitlines():
            s = raw.strip()
            if not s:
                continue
            if s.startswith("$ "):
                commands.append(s[2:].strip())
                continue
            rel = None
            t = re.search(r"\s~(\d+(?:\.\d+)?)%$", s)
            if t:
                rel = float(t.group(1)) / 100.0
                s = s[:t.start()]
            nth = 1
            t = re.search(r"\s@(\d+)$", s)
            if t:
                nth = int(t.group(1))
                s = s[:t.start()]
            q, _, p = s.partition("=>")
            quoted = _pattern(q, where)
            printed = _pattern(p if p.strip() else q, where)
            expects.append(Expect(quoted, printed, rel, nth, s))
        if not commands:
            raise SystemExit(f"{where}: a check block needs at least one '$ command' line")
        blocks.append(Block(path, line, bool(m.group("fast")), commands, expects, region))
    return blocks


def _number(s):
    try:
        return float(s.replace(" ", "").replace("\u2009", ""))
    except ValueError:
        return None


def quantum(quoted: str) -> float:
    """Half a unit in the last quoted digit of a number."""
    s = quoted.replace(" ", "").replace("\u2009", "")
    mant, _, exp = s.lower().partition("e")
    decimals = len(mant.partition(".")[2])
    return 0.5 * 10.0 ** (int(exp or 0) - decimals)


def agrees(quoted: str, printed: str, rel=None) -> bool:
    """Whether a printed value is the quoted one (at the quoted digits, or
    within ``rel``)."""
    q, p = _number(quoted), _number(printed)
    if q is None or p is None:
        return quoted.strip() == printed.strip()
    if not (math.isfinite(q) and math.isfinite(p)):
        return repr(q) == repr(p)
    if rel is not None:
        return abs(p - q) <= rel * abs(q)
    return abs(p - q) <= quantum(quoted) * (1 + 1e-9)


def _normal(s):
    return " ".join(s.split())


def _workdir(cache):
    """The scratch directory of this check, shared by every block (so a
    command may read what an earlier block's command wrote)."""
    if "__dir__" not in cache:
        work = tempfile.mkdtemp(prefix="check_readme_")
        for name in LINKED:
            if os.path.exists(os.path.join(ROOT, name)):
                os.symlink(os.path.join(ROOT, name), os.path.join(work, name))
        cache["__dir__"] = work
    return cache["__dir__"]


def run_commands(commands, timeout, cache):
    """(output, failure message or None) of a block's commands, in order;
    a command run before (in another block) is not run again."""
    work = _workdir(cache)
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = []
    for cmd in commands:
        if cmd not in cache:
            t0 = time.perf_counter()
            try:
                r = subprocess.run(["bash", "-c", cmd], cwd=work, env=env, capture_output=True, text=True,
                                   timeout=timeout)
            except subprocess.TimeoutExpired:
                cache[cmd] = ("", f"`{cmd}` ran past {timeout:g} s")
            else:
                text = r.stdout + r.stderr
                print(f"  ran `{cmd}` ({time.perf_counter() - t0:.1f} s, exit {r.returncode})", flush=True)
                failure = None if r.returncode == 0 else (
                    f"`{cmd}` exited with {r.returncode}:\n" + "\n".join(text.rstrip().splitlines()[-15:]))
                cache[cmd] = (text, failure)
        text, failure = cache[cmd]
        out.append(text)
        if failure:
            return "".join(out), failure
    return "".join(out), None


def check_block(b: Block, timeout, cache) -> list[str]:
    """One line per problem of a block (empty: it agrees)."""
    where = f"{os.path.relpath(b.path)}:{b.line}"
    problems = []
    region = _normal(b.text)
    for cmd in b.commands:
        if _normal(cmd) not in region:
            problems.append(f"{where}: the command `{cmd}` is not shown in the block it checks")
    quoted = []
    for e in b.expects:
        m = e.quoted.search(b.text)
        if m is None:
            m2 = e.quoted.search(region)
            if m2 is None:
                problems.append(f"{where}: no quoted number for `{e.text}` in the block")
                quoted.append(None)
                continue
            m = m2
        quoted.append(m.group(1))
    out, failure = run_commands(b.commands, timeout, cache)
    if failure:
        return problems + [f"{where}: {failure}"]
    for e, q in zip(b.expects, quoted):
        if q is None:
            continue
        found = list(e.printed.finditer(out)) or list(e.printed.finditer(_normal(out)))
        m = found[e.nth - 1] if len(found) >= e.nth else None
        if m is None:
            tail = "\n    ".join(out.rstrip().splitlines()[-8:])
            problems.append(f"{where}: the output has no match {e.nth} for `{e.text}`; it ends:\n    {tail}")
            continue
        p = m.group(1)
        ok = agrees(q, p, e.rel)
        tol = f" (within {e.rel:.0%})" if e.rel is not None else ""
        print(f"  {'ok  ' if ok else 'FAIL'} quoted {q}, printed {p}{tol}")
        if not ok:
            problems.append(f"{where}: the README quotes {q} but `{' && '.join(b.commands)}` prints {p}{tol} "
                            f"(`{e.text}`)")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", default=[os.path.join(ROOT, "README.md")],
                    help="Markdown files (default: the README)")
    ap.add_argument("--fast", action="store_true", help="only the blocks marked fast")
    ap.add_argument("--list", action="store_true", help="list the blocks, run nothing")
    ap.add_argument("--timeout", type=float, default=None,
                    help="seconds per command (default 300 with --fast, 1800 otherwise)")
    a = ap.parse_args(argv)
    timeout = a.timeout or (300.0 if a.fast else 1800.0)
    blocks = [b for f in a.files for b in parse(f)]
    chosen = [b for b in blocks if b.fast or not a.fast]
    if a.list:
        for b in blocks:
            print(f"{os.path.relpath(b.path)}:{b.line}: {'fast' if b.fast else 'slow'}, "
                  f"{len(b.expects)} numbers: " + " && ".join(b.commands))
        return 0
    if not chosen:
        print("no check blocks")
        return 1
    problems, cache, t0 = [], {}, time.perf_counter()
    for b in chosen:
        print(f"{os.path.relpath(b.path)}:{b.line}: " + " && ".join(b.commands), flush=True)
        problems += check_block(b, timeout, cache)
    if "__dir__" in cache:
        shutil.rmtree(cache["__dir__"], ignore_errors=True)
    n = sum(len(b.expects) for b in chosen)
    print(f"{len(chosen)} blocks, {n} numbers, {time.perf_counter() - t0:.1f} s: "
          + ("all agree" if not problems else f"{len(problems)} problems"))
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
