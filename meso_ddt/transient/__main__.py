"""``python -m meso_ddt.transient run CONFIG.toml [--set section.key=value] -o FILE.nc``

A stand-alone entry for the transient solver (the project CLI ``meso-ddt run``
calls the same :func:`run_from_toml`). Invalid input: one line per problem on
stderr, exit code 2, no traceback.
"""
from __future__ import annotations

import argparse
import sys

from ..params import ParameterError
from .run import run_from_toml


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m meso_ddt.transient")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a piston-driven tube from a TOML config")
    r.add_argument("config")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    r.add_argument("-o", "--output", required=True)
    r.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    try:
        run_from_toml(a.config, a.set, a.output, progress=not a.no_progress)
    except ParameterError as e:
        for m in e.errors:
            print(f"error: {m}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
