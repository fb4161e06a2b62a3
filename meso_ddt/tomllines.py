"""Point configuration errors at their TOML line.

Validation messages start with the dotted name of what is wrong
(``grid.dx = ...``, ``unknown key run.cfll: ...``, ``params.phi0 = ...``,
``[params] unknown parameter 'gama' ...``). :func:`annotate` finds that key
in the file's text and appends `` (line N)``.
"""
from __future__ import annotations

import re

_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+|\"[^\"]+\")\s*=")
_TABLE = re.compile(r"^\s*\[+\s*([A-Za-z0-9_.\-]+)\s*\]+")
_MSG = [
    re.compile(r"^(?:unknown key )?([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\b"),
    re.compile(r"^\[([A-Za-z_][A-Za-z0-9_]*)\] unknown parameter '([^']+)'"),
    re.compile(r"^unknown section \[([A-Za-z_][A-Za-z0-9_]*)\]()"),
]


def key_lines(text: str) -> dict:
    """{(table, key): line} for every ``key = value`` line, and
    {(table, ''): line} for every table header (1-based lines)."""
    out = {}
    table = ""
    for n, line in enumerate(text.splitlines(), start=1):
        m = _TABLE.match(line)
        if m:
            table = m.group(1)
            out.setdefault((table, ""), n)
            continue
        m = _KEY.match(line)
        if m:
            key = m.group(1).strip('"')
            if "." in key and not table:
                t, k = key.split(".", 1)
                out.setdefault((t, k), n)
            out.setdefault((table, key), n)
    return out


def annotate(messages, text: str) -> list[str]:
    """Messages with `` (line N)`` appended where the key is found in ``text``."""
    lines = key_lines(text)
    out = []
    for msg in messages:
        where = None
        for rx in _MSG:
            m = rx.match(msg)
            if m:
                where = lines.get((m.group(1), m.group(2))) or lines.get((m.group(1), ""))
                break
        out.append(f"{msg} (line {where})" if where else msg)
    return out
