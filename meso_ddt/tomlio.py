"""TOML in and out: the one loader of configuration files, the one writer
of embedded settings, the one grammar of ``--set`` settings, and errors
pointed at their line.

Validation messages start with the dotted name of what is wrong
(``grid.dx = ...``, ``unknown key run.cfll: ...``, ``params.phi0 = ...``,
``[params] unknown parameter 'gama' ...``, ``[[sweep]] #2: ...``,
``sweep 'a'.values.R ...``); :func:`annotate` finds that key in the
file's text and says ``FILE:LINE: message``, or, for a key given with
``--set``, ``--set grid.dx=abc: message`` (the mistake is on the command
line, not in the file).

``--set`` grammar (:func:`parse_set`): ``SECTION.KEY=VALUE`` or
``NAME=VALUE``, a bare name meaning ``params.NAME``; the value is read as
TOML (numbers, ``true``/``false``, quoted strings, arrays), anything else
is the string itself.
"""
from __future__ import annotations

import json
import re
import tomllib

import tomli_w

from dataclasses import dataclass

from .spec import ParameterError, did_you_mean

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


@dataclass(frozen=True)
class Setting:
    """One setting from the command line or the Python API: ``section``,
    ``key``, ``value`` (typed) and ``label``, how the user wrote it
    (``--set grid.dx=1e-5``), which messages about it start with.

    >>> parse_set("phi0=0.7")
    Setting(section='params', key='phi0', value=0.7, label='--set phi0=0.7')
    """
    section: str
    key: str
    value: object
    label: str

    @property
    def name(self) -> str:
        return f"{self.section}.{self.key}"


def parse_set(text: str, label: str | None = None) -> Setting:
    """``SECTION.KEY=VALUE`` or ``NAME=VALUE`` (meaning ``params.NAME``) as a
    :class:`Setting`; the value is read by :func:`value`. Raises
    :class:`ParameterError` for text that is not of that form."""
    label = f"--set {text}" if label is None else label
    name, sep, raw = str(text).partition("=")
    return _setting(name, value(raw.strip()) if sep else None, label, bool(sep))


def _setting(name, val, label, ok=True) -> Setting:
    section, dot, key = str(name).strip().partition(".")
    if not dot:
        section, key = "params", section
    if not ok or not section or not key.strip():
        raise ParameterError([f"{label}: must be SECTION.KEY=VALUE or NAME=VALUE (NAME a parameter, "
                              f"meaning params.NAME), e.g. --set phi0=0.7 or --set grid.dx=1e-5"])
    return Setting(section.strip(), key.strip(), val, label)


def settings(sets, errors: list | None = None) -> list[Setting]:
    """The :class:`Setting` list of ``sets``: ``--set`` texts (a list of
    ``"NAME=VALUE"``) or a dict ``{"piston.u_p": 100.0, "phi0": 0.7}`` (values
    taken as given). Every malformed one is reported at once: raised as a
    :class:`ParameterError`, or appended to ``errors`` if given (and left out)."""
    if not sets:
        return []
    if isinstance(sets, str):
        sets = [sets]
    out, bad = [], []
    items = ([(k, v, f"set[{k!r}] = {v!r}") for k, v in sets.items()] if isinstance(sets, dict)
             else [(t, None, None) for t in sets])
    for name, val, label in items:
        try:
            out.append(parse_set(name) if label is None else _setting(name, val, label))
        except ParameterError as e:
            bad += e.errors
    if bad and errors is None:
        raise ParameterError(bad)
    if errors is not None:
        errors += bad
    return out


def apply_settings(doc: dict, sets, sections) -> list[str]:
    """Put every :class:`Setting` of ``sets`` into ``doc`` (in place; a
    setting replaces the file's value); one message for each whose section
    is not one of ``sections`` (that one is left out)."""
    errors = []
    for s in sets:
        if s.section not in sections:
            errors.append(f"{s.label}: unknown section [{s.section}]"
                          f"{did_you_mean(s.section, sections)}: allowed sections are "
                          f"{', '.join(sections)} (a bare NAME means params.NAME)")
            continue
        table = doc.setdefault(s.section, {})
        if isinstance(table, dict):
            table[s.key] = s.value
    return errors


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


_SWEEP_HEAD = re.compile(r"^\s*\[\[\s*sweep\s*\]\]")
_SWEEP_SUB = re.compile(r"^\s*\[\s*sweep\.([A-Za-z0-9_.\-]+)\s*\]")
_SWEEP_MSG = re.compile(r"^(?:\[\[sweep\]\] #(\d+)|sweep '([^']*)')")
_SWEEP_KEY = [re.compile(r"^\.(values\.[A-Za-z_][A-Za-z0-9_]*)"),
              re.compile(r"^: (name) = "),
              re.compile(r"^: unknown key '([^']+)'"),
              re.compile(r"^: unknown parameter '([^']+)'"),
              re.compile(r"^: parameter '([^']+)'"),
              re.compile(r"^(?: point \{[^}]*\})?: ([A-Za-z_][A-Za-z0-9_]*) = ")]
_DOTTED_KEY = re.compile(r"^\s*([A-Za-z0-9_.\-]+)\s*=")
_NAME_LINE = re.compile(r"^\s*name\s*=\s*[\"']([^\"']*)[\"']")


def sweep_blocks(text: str) -> list[dict]:
    """Per ``[[sweep]]`` table of a sweep file, in order: ``{"line": its
    header's line, "name": its name, "keys": {dotted key: line}}`` (keys of
    its ``[sweep.params]`` as ``params.KEY``)."""
    blocks, sub = [], ""
    for n, line in enumerate(text.splitlines(), start=1):
        if _SWEEP_HEAD.match(line):
            blocks.append({"line": n, "name": None, "keys": {}})
            sub = ""
            continue
        m = _SWEEP_SUB.match(line)
        if m and blocks:
            sub = m.group(1) + "."
            continue
        if _TABLE.match(line):
            sub = None                   # another table: not in a sweep block
            continue
        m = _DOTTED_KEY.match(line)
        if m and blocks and sub is not None:
            key = sub + m.group(1)
            blocks[-1]["keys"].setdefault(key, n)
            if key == "name" and (nm := _NAME_LINE.match(line)):
                blocks[-1]["name"] = nm.group(1)
    return blocks


def _sweep_line(msg: str, blocks: list) -> int | None:
    """The line of a sweep file a ``[[sweep]] #N ...``/``sweep 'NAME' ...``
    message is about: its key's line in that block, else the block's header."""
    m = _SWEEP_MSG.match(msg)
    if not m:
        return None
    if m.group(1):
        i = int(m.group(1)) - 1
        block = blocks[i] if 0 <= i < len(blocks) else None
    else:
        block = next((b for b in blocks if b["name"] == m.group(2)), None)
    if block is None:
        return None
    rest = msg[m.end():]
    for rx in _SWEEP_KEY:
        k = rx.match(rest)
        if k:
            keys = block["keys"]
            name = k.group(1)
            for key in (name, f"values.{name}", f"params.{name}"):
                if key in keys:
                    return keys[key]
            break
    return block["line"]


def annotate(messages, text: str, path: str | None = None, sets=()) -> list[str]:
    """Messages pointed at where their key was given: ``LABEL: message``
    for a key set by one of ``sets`` (:class:`Setting`; the command line or
    the API), else the line of ``text`` that holds it, ``PATH:LINE:
    message`` (``PATH: message`` where no line is found); without ``path``,
    `` (line N)`` appended."""
    lines = key_lines(text)
    blocks = sweep_blocks(text) if "[[" in text else []
    given = {(s.section, s.key): s.label for s in sets}
    out = []
    for msg in messages:
        where, key = None, None
        for rx in _MSG:
            m = rx.match(msg)
            if m:
                key = (m.group(1), m.group(2))
                where = lines.get(key) or lines.get((m.group(1), ""))
                break
        if key in given:
            out.append(f"{given[key]}: {msg}")
            continue
        where = where or _sweep_line(msg, blocks)
        if path is None:
            out.append(f"{msg} (line {where})" if where else msg)
        else:
            out.append(f"{path}:{where}: {msg}" if where else f"{path}: {msg}")
    return out
