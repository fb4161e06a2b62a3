"""TOML in and out: the one loader of configuration files, the one writer
of embedded settings, and errors pointed at their line.

Validation messages start with the dotted name of what is wrong
(``grid.dx = ...``, ``unknown key run.cfll: ...``, ``params.phi0 = ...``,
``[params] unknown parameter 'gama' ...``); :func:`annotate` finds that
key in the file's text and appends `` (line N)``.
"""
from __future__ import annotations

import json
import re
import tomllib

import tomli_w

from .spec import ParameterError

_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+|\"[^\"]+\")\s*=")
_TABLE = re.compile(r"^\s*\[+\s*([A-Za-z0-9_.\-]+)\s*\]+")
_MSG = [
    re.compile(r"^(?:unknown key )?([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)\b"),
    re.compile(r"^\[([A-Za-z_][A-Za-z0-9_]*)\] unknown parameter '([^']+)'"),
    re.compile(r"^unknown section \[([A-Za-z_][A-Za-z0-9_]*)\]()"),
    re.compile(r"^()([A-Za-z_][A-Za-z0-9_]*) = .* is a key outside any \[section\]"),
]


def read(path, what: str = "config") -> tuple[dict, str]:
    """(document, text) of the TOML file ``path``; a missing, unreadable or
    malformed file is a :class:`ParameterError` naming ``what`` and the path
    (a syntax error with its line and column)."""
    p = str(path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise ParameterError([f"{what} = {p!r}: file not found"]) from None
    except OSError as e:
        raise ParameterError([f"{what} = {p!r}: cannot read: {e.strerror or e}"]) from None
    text = raw.decode("utf-8", errors="replace")
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        raise ParameterError([f"{what} = {p!r} is not valid TOML: {e}"]) from None


def load_checked(path, check, what: str = "config"):
    """``check(document)`` of the file ``path``; its :class:`ParameterError`
    comes back with every message as ``FILE:LINE: message`` where the key
    is found in the file (``FILE: message`` otherwise)."""
    doc, text = read(path, what)
    try:
        return check(doc)
    except ParameterError as e:
        raise ParameterError(annotate(e.errors, text, str(path))) from None


def value(raw: str):
    """The TOML value of ``raw`` (number, boolean, quoted string, array);
    anything that is not TOML is the string itself."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def drop_none(d):
    """``d`` without its None values, recursively (TOML has no null)."""
    if isinstance(d, dict):
        return {k: drop_none(v) for k, v in d.items() if v is not None}
    return d


def dumps(doc: dict) -> str:
    """TOML text of ``doc`` (None values left out)."""
    return tomli_w.dumps(drop_none(doc))


def loads(text: str) -> dict:
    return tomllib.loads(text)


def sorted_doc(d):
    """``d`` with its keys sorted, recursively: one text per document."""
    if isinstance(d, dict):
        return {k: sorted_doc(d[k]) for k in sorted(d)}
    return d


def embedded(text: str) -> dict:
    """A settings attribute of an output file (TOML, the one encoding of
    embedded settings) as a document; the JSON that files written before
    held is read too; {} for none."""
    if not text:
        return {}
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return json.loads(text)


def params_toml(params, **sections) -> str:
    """The resolved parameters (and any extra non-empty sections) as TOML
    text, for the ``config`` attribute of output files."""
    doc = {"params": params.as_dict()}
    doc.update({k: v for k, v in sections.items() if v})
    return dumps(doc)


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


def annotate(messages, text: str, path: str | None = None) -> list[str]:
    """Messages pointed at the line of ``text`` that holds their key:
    ``PATH:LINE: message`` (``PATH: message`` where no line is found); without
    ``path``, `` (line N)`` appended."""
    lines = key_lines(text)
    out = []
    for msg in messages:
        where = None
        for rx in _MSG:
            m = rx.match(msg)
            if m:
                where = lines.get((m.group(1), m.group(2))) or lines.get((m.group(1), ""))
                break
        if path is None:
            out.append(f"{msg} (line {where})" if where else msg)
        else:
            out.append(f"{path}:{where}: {msg}" if where else f"{path}: {msg}")
    return out
