"""The shape of src/dipc against issue 20's targets: modules at the top level (and how many are
more than re-exports), hand-written lines (generated code left out), functions over 80 lines or
over 12 parameters, and ruff's complexity above 20. ``python benchmarks/shape.py [REPO]``
(default: this checkout) prints them as JSON; ``--list`` names the functions too."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path


def _is_shim(path: Path) -> bool:
    """A module of imports (and ``__all__``) only, past its docstring."""
    body = [n for n in ast.parse(path.read_text()).body
            if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
    return all(isinstance(n, (ast.Import, ast.ImportFrom))
               or (isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in n.targets))
               for n in body)


def _functions(files, root: Path):
    """(over 80 lines, over 12 parameters): "module:function:count" each."""
    long, wide = [], []
    for path in files:
        for n in ast.walk(ast.parse(path.read_text())):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = n.args
                k = len([x for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")])
                lines = n.end_lineno - n.lineno + 1
                if lines > 80:
                    long.append(f"{path.relative_to(root)}:{n.name}:{lines}")
                if k > 12:
                    wide.append(f"{path.relative_to(root)}:{n.name}:{k}")
    return long, wide


def shape(repo: Path) -> tuple[dict, list[str]]:
    root = repo / "src" / "dipc"
    top = list(root.glob("*.py"))
    hand = [p for p in root.rglob("*.py") if "generated" not in p.parts and "__pycache__" not in p.parts]
    long, wide = _functions(hand, root)
    out = subprocess.run(["ruff", "check", "--isolated", "--select", "C901", "--config",
                          "lint.mccabe.max-complexity=20", "--output-format", "concise", str(root)],
                         capture_output=True, text=True).stdout
    complex_ = [line for line in out.splitlines() if "C901" in line and "/generated/" not in line]
    numbers = {"top_modules": len(top), "top_non_shim": len([p for p in top if not _is_shim(p)]),
               "hand_lines": sum(len(p.read_text().splitlines()) for p in hand),
               "funcs_over_80": len(long), "funcs_over_12_params": len(wide),
               "complexity_over_20": len(complex_)}
    return numbers, long + wide + complex_


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--list"]
    numbers, names = shape(Path(args[0]) if args else Path(__file__).resolve().parent.parent)
    print(json.dumps(numbers, indent=1))
    if "--list" in sys.argv:
        print("\n".join(names))
