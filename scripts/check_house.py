#!/usr/bin/env python
"""The house limits (docs/numerics.md, README "Numerics"), measured from the source by its AST.

    python scripts/check_house.py            # the package meso_ddt/ of this checkout
    python scripts/check_house.py --json     # the same as JSON
    python scripts/check_house.py PATH/pkg   # any package directory

Three checks, each printed as a short table:

1. every Numba kernel (a function decorated with ``njit``, ``jit``,
   ``vectorize`` or ``guvectorize``, however it is reached: ``@njit``,
   ``@njit(cache=True)``, ``@numba.njit``, ``@meso_ddt._numba.njit``, ...)
   with more than ``--max-args`` (12) parameters (positional, keyword-only,
   ``*args`` and ``**kw`` each count one);
2. every module of the package over ``--max-lines`` (500) lines;
3. every import cycle among the package's modules. The graph has an edge
   a -> b for each import in a that names the package module b (absolute or
   relative; ``from . import b`` is an edge to the submodule b when b is one,
   else to the package's ``__init__``). Imports at module level (in ``if`` /
   ``try`` / class bodies too: they run on import) and imports inside
   functions are kept apart; imports under ``if TYPE_CHECKING:`` are left
   out (they never run). The package ``__init__`` files an import runs on
   the way to its module are not edges (as in pylint's cyclic-import). A cycle whose edges are all module-level is a
   *module-level* cycle: those break the limit. A cycle that needs at least
   one function-level import is listed as *function-level*, for
   information.

Exit status 1 when any limit is broken (a long kernel, a long module, a
module-level cycle), else 0. Standard library only; nothing is imported
from the package.
"""
from __future__ import annotations

import argparse
import ast
import json
import sys
from collections import deque
from pathlib import Path

KERNEL_DECORATORS = {"njit", "jit", "vectorize", "guvectorize"}


# ----------------------------------------------------------------- modules

def package_modules(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under the package
    directory ``root`` (a package ``__init__`` is named by its package)."""
    root = root.resolve()
    out = {}
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if any(p.startswith(".") or p == "__pycache__" for p in parts):
            continue
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


# ----------------------------------------------------------------- kernels

def _decorator_name(node: ast.expr) -> str | None:
    """The last name of a decorator expression: ``njit`` for ``@njit``,
    ``@njit(...)``, ``@numba.njit``, ``@meso_ddt._numba.njit(...)``."""
    if isinstance(node, ast.Call):
        node = node.func
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def n_params(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
            + (a.vararg is not None) + (a.kwarg is not None))


def kernels(tree: ast.AST):
    """(name, line, number of parameters) of every decorated kernel."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if any(_decorator_name(d) in KERNEL_DECORATORS for d in node.decorator_list):
                yield node.name, node.lineno, n_params(node)


# ----------------------------------------------------------------- imports

def _is_type_checking(test: ast.expr) -> bool:
    return ((isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _imports(tree: ast.Module):
    """(import node, 'module' | 'function') for every import that runs,
    module level meaning outside any function body."""
    def visit(node, kind):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, kind
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for c in child.orelse:          # the else branch does run
                    yield from visit(ast.Module(body=[c], type_ignores=[]), kind)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                yield from visit(child, "function")
            else:
                yield from visit(child, kind)
    yield from visit(tree, "module")


def _targets(node, modname: str, is_pkg: bool, modules: set[str]) -> set[str]:
    """The package modules one import statement names."""
    out = set()
    if isinstance(node, ast.Import):
        for alias in node.names:
            name = alias.name
            # `import a.b.c` binds a.b.c (and runs a, a.b): the edge is to
            # the deepest package module named
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name:
                out.add(name)
        return out
    if node.level:
        base = modname if is_pkg else modname.rpartition(".")[0]
        for _ in range(node.level - 1):
            base = base.rpartition(".")[0]
        base = f"{base}.{node.module}" if node.module else base
    else:
        base = node.module or ""
    if not base:
        return out
    bound_parent = False
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        if sub in modules:
            out.add(sub)
        else:
            bound_parent = True
    if bound_parent or not node.names:
        name = base
        while name and name not in modules:
            name = name.rpartition(".")[0]
        if name:
            out.add(name)
    return out


def import_graph(modules: dict[str, Path], trees: dict[str, ast.Module]):
    """{kind: {a: {b: first line}}} for kind in module, function."""
    names = set(modules)
    graph = {"module": {m: {} for m in modules}, "function": {m: {} for m in modules}}
    for m, tree in trees.items():
        is_pkg = modules[m].name == "__init__.py"
        for node, kind in _imports(tree):
            for t in _targets(node, m, is_pkg, names):
                if t != m:
                    graph[kind][m].setdefault(t, node.lineno)
    return graph


def _shortest_path(adj, src, dst):
    """Shortest path src -> ... -> dst in adj, as a node list, or None."""
    prev = {src: None}
    q = deque([src])
    while q:
        u = q.popleft()
        if u == dst:
            path = []
            while u is not None:
                path.append(u)
                u = prev[u]
            return path[::-1]
        for v in sorted(adj.get(u, ())):
            if v not in prev:
                prev[v] = u
                q.append(v)
    return None


def _canonical(cycle):
    """A cycle [a, b, ..., a] rotated to start at its least member."""
    ring = cycle[:-1]
    i = ring.index(min(ring))
    ring = ring[i:] + ring[:i]
    return tuple(ring + [ring[0]])


def import_cycles(graph):
    """[(kind, [a, b, ..., a], [edge kinds])]: for each module-level import
    a -> b lying on a cycle of module-level imports, the shortest such
    cycle; then, for each function-level import a -> b lying on a cycle,
    the shortest cycle through it (any imports). Deduplicated."""
    mod = {a: set(bs) for a, bs in graph["module"].items()}
    full = {a: set(bs) | set(graph["function"][a]) for a, bs in graph["module"].items()}
    seen, out = set(), []

    def edge_kind(a, b):
        return "module" if b in graph["module"][a] else "function"

    for kind, adj, edges in (("module-level", mod, graph["module"]),
                             ("function-level", full, graph["function"])):
        for a in sorted(edges):
            for b in sorted(edges[a]):
                if kind == "function-level" and b in graph["module"][a]:
                    continue
                back = _shortest_path(adj, b, a)
                if back is None:
                    continue
                cyc = _canonical([a] + back)
                if cyc in seen:
                    continue
                seen.add(cyc)
                kinds = [edge_kind(x, y) for x, y in zip(cyc, cyc[1:])]
                out.append(("module-level" if all(k == "module" for k in kinds)
                            else "function-level", list(cyc), kinds))
    return out


# ----------------------------------------------------------------- report

def check(root: Path, max_args: int = 12, max_lines: int = 500) -> dict:
    modules = package_modules(root)
    trees, lines = {}, {}
    for m, f in modules.items():
        text = f.read_text(encoding="utf-8")
        lines[m] = len(text.splitlines())
        trees[m] = ast.parse(text, filename=str(f))
    base = root.resolve().parent
    long_kernels = [
        {"module": m, "file": str(modules[m].relative_to(base)), "kernel": name,
         "line": line, "params": n}
        for m in modules for name, line, n in kernels(trees[m]) if n > max_args]
    long_modules = [{"module": m, "file": str(modules[m].relative_to(base)), "lines": lines[m]}
                    for m in modules if lines[m] > max_lines]
    cycles = [{"kind": kind, "cycle": cyc, "edges": kinds}
              for kind, cyc, kinds in import_cycles(import_graph(modules, trees))]
    n_kernels = sum(1 for m in modules for _ in kernels(trees[m]))
    ok = not long_kernels and not long_modules and not any(
        c["kind"] == "module-level" for c in cycles)
    return {"package": root.resolve().name, "modules": len(modules), "kernels": n_kernels,
            "max_args": max_args, "max_lines": max_lines,
            "long_kernels": sorted(long_kernels, key=lambda r: -r["params"]),
            "long_modules": sorted(long_modules, key=lambda r: -r["lines"]),
            "cycles": cycles, "ok": ok}


def print_report(r: dict) -> None:
    print(f"{r['package']}: {r['modules']} modules, {r['kernels']} Numba kernels")
    print(f"\nkernels over {r['max_args']} parameters: {len(r['long_kernels'])}")
    if r["long_kernels"]:
        w = max(len(k["file"]) + len(str(k["line"])) + 1 for k in r["long_kernels"])
        for k in r["long_kernels"]:
            print(f"  {(k['file'] + ':' + str(k['line'])).ljust(w)}  {k['kernel']:<28} {k['params']:>3}")
    print(f"\nmodules over {r['max_lines']} lines: {len(r['long_modules'])}")
    for k in r["long_modules"]:
        print(f"  {k['file']:<44} {k['lines']:>5}")
    n_mod = sum(c["kind"] == "module-level" for c in r["cycles"])
    print(f"\nimport cycles: {n_mod} module-level (break the limit), "
          f"{len(r['cycles']) - n_mod} function-level (reported only)")
    for c in r["cycles"]:
        arrows = "".join(f" {'->' if k == 'module' else '~>'} {b}"
                         for k, b in zip(c["edges"], c["cycle"][1:]))
        print(f"  {c['kind']:<15} {c['cycle'][0]}{arrows}")
    if r["cycles"]:
        print("  (-> module-level import, ~> import inside a function)")
    print("\n" + ("OK" if r["ok"] else "LIMITS BROKEN"))


def main(argv=None) -> int:
    here = Path(__file__).resolve().parent.parent / "meso_ddt"
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("package", nargs="?", type=Path, default=here,
                    help="the package directory (default: meso_ddt/ of this checkout)")
    ap.add_argument("--max-args", type=int, default=12)
    ap.add_argument("--max-lines", type=int, default=500)
    ap.add_argument("--json", action="store_true", help="print the report as JSON")
    a = ap.parse_args(argv)
    if not (a.package / "__init__.py").is_file():
        ap.error(f"{a.package} is not a package directory (no __init__.py)")
    r = check(a.package, a.max_args, a.max_lines)
    if a.json:
        print(json.dumps(r, indent=1))
    else:
        print_report(r)
    return 0 if r["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
