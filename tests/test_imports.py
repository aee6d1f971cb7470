"""The import graph: data flows one way, so no module of the package imports its way back.

Every ``import`` of a dipc module is an edge, at the top of a file or inside a function (a lazy
import is still a dependency). The graph has no cycles, and nothing imports the package root
``dipc/__init__`` for a name it defines (``from . import __version__`` was one).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import dipc
from dipc._moved import MOVED

PKG = Path(dipc.__file__).resolve().parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts
            and p.name != "_template.py" and p.name != "_switch_template.py"}


def _edges(name: str, path: Path, known: set[str]) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("dipc"):
                continue
            mod = MOVED.get(mod, mod)  # an old path of a moved module is an edge to the module
            for alias in node.names:
                sub = MOVED.get(f"{mod}.{alias.name}", f"{mod}.{alias.name}")
                out.add(sub if sub in known else mod)
        elif isinstance(node, ast.Import):
            out |= {MOVED.get(a.name, a.name) for a in node.names if a.name.startswith("dipc")}
    return {m for m in out if m in known and m != name}


@functools.cache
def _parsed_graph():
    mods = _modules()
    return {n: frozenset(_edges(n, p, set(mods))) for n, p in mods.items()}


def _graph():
    """module -> the dipc modules it imports (parsed once per process; a fresh dict each call)."""
    return {n: set(deps) for n, deps in _parsed_graph().items()}


def test_no_module_imports_names_from_the_package_root():
    g = _graph()
    up = sorted(n for n, deps in g.items() if "dipc" in deps and n != "dipc")
    assert not up, f"modules that import from dipc/__init__: {up}"


def test_the_import_graph_has_no_cycles():
    g = _graph()
    g.pop("dipc")  # the root imports everything to offer it; nothing imports it back (above)
    state: dict[str, int] = {}
    cycles = []

    def visit(n, stack):
        state[n] = 1
        for d in sorted(g.get(n, ())):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack + [d])
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n, [n])
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_importing_dipc_loads_no_scipy_solver():
    """``import dipc`` (every ``dipc`` command, ``python -m dipc.data``) starts without scipy's
    solvers: the LQR design, ``simulate_ivp``, trajopt and the fit import theirs when called
    (scipy.integrate and scipy.linalg were once most of the import's time)."""
    import subprocess
    import sys

    code = ("import sys, dipc; print(' '.join(sorted(m for m in sys.modules if m.split('.')[:2] "
            "in (['scipy', 'integrate'], ['scipy', 'linalg'], ['scipy', 'optimize'], "
            "['scipy', 'signal'], ['scipy', 'special']))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == []
