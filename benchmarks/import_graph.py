"""The shape of aquaevo's import graph: nodes, edges, depth and circles.

    python benchmarks/import_graph.py [--modules] [--json]

Reads every import of ``src/aquaevo``, ``benchmarks/`` and ``studies/`` from the source (AST:
imports inside functions count too; tests are left out). A node is a module at the top of the
package or a whole subpackage, and ``benchmarks`` and ``studies`` are one node each
(``--modules``: every module is its own node). An edge is one importer -> imported pair of
distinct nodes. The depth is the number of nodes on the longest chain of imports once every
circle is taken as one node. A circle is a set of nodes that reach each other (a strongly
connected component of more than one node)."""

from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "aquaevo"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    """Every module of the package by dotted name, each benchmark script as benchmarks.X and each
    study's script as studies.STUDY.X."""
    out = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    out.update({f"benchmarks.{p.stem}": p for p in (ROOT / "benchmarks").glob("*.py")})
    out.update({f"studies.{p.parent.name}.{p.stem}": p for p in (ROOT / "studies").glob("*/*.py")})
    return out


def imported(path: Path, name: str, known: set[str]) -> set[str]:
    """The package's modules that ``path`` (module ``name``) imports, each resolved to the
    longest known module name (``from aquaevo.x import y`` is aquaevo.x.y when that is a module)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t.startswith("aquaevo") and t != name:
                out.add(t)
                break  # the longest resolution of a `from` import is enough
    return out


def node_of(module: str, per_module: bool) -> str:
    top = module.partition(".")[0]
    if per_module or top in ("benchmarks", "studies"):
        return top if top in ("benchmarks", "studies") and not per_module else module
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def graph(per_module: bool = False) -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    out: dict[str, set[str]] = {}
    for name, path in mods.items():
        src = node_of(name, per_module)
        out.setdefault(src, set())
        for target in imported(path, name, known):
            dst = node_of(target, per_module)
            if dst != src:
                out[src].add(dst)
            out.setdefault(dst, set())
    return out


def circles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan's algorithm)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def depth(g: dict[str, set[str]]) -> int:
    """Nodes on the longest import chain, each circle counted as one node."""
    comp = {v: v for v in g}
    for c in circles(g):
        for v in c:
            comp[v] = c[0]
    dag: dict[str, set[str]] = {}
    for v, ws in g.items():
        dag.setdefault(comp[v], set()).update(comp[w] for w in ws if comp[w] != comp[v])
    memo: dict[str, int] = {}

    def longest(v):
        if v not in memo:
            memo[v] = 1 + max((longest(w) for w in dag.get(v, ())), default=0)
        return memo[v]

    return max(longest(v) for v in dag)


def summary(per_module: bool = False) -> dict:
    g = graph(per_module)
    return {"nodes": len(g), "edges": sum(len(v) for v in g.values()), "depth": depth(g),
            "circles": circles(g),
            "top_modules": sorted(p.name for p in PACKAGE.glob("*.py"))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", action="store_true", help="every module its own node")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    s = summary(args.modules)
    if args.json:
        print(json.dumps(s, indent=2))
        return
    print(f"{s['nodes']} nodes, {s['edges']} edges, depth {s['depth']}, "
          f"{len(s['circles'])} circles; {len(s['top_modules'])} modules at the top of the package")
    for c in s["circles"]:
        print("circle:", " <-> ".join(c))


if __name__ == "__main__":
    main()
