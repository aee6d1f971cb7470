"""The old import paths of the modules that moved into sub-packages (issue 20, dipc/_moved.py):
each old name is the very module object of its new name, by ``import``, by ``from dipc import``,
as an attribute of the package, through ``mock.patch`` and in a pickle that names the old
module; a name that never existed still fails; no file sits at an old path."""

from __future__ import annotations

import importlib
import pickle
import subprocess
import sys
from pathlib import Path
from unittest import mock

import pytest

import dipc
from dipc._moved import MOVED

SRC = Path(dipc.__file__).resolve().parent.parent


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_name_imports_the_new_module_itself(old):
    new = importlib.import_module(MOVED[old])
    assert importlib.import_module(old) is new
    assert sys.modules[old] is new and new.__name__ == MOVED[old]
    parent, _, leaf = old.rpartition(".")
    assert getattr(importlib.import_module(parent), leaf) is new


@pytest.mark.parametrize("old", sorted(MOVED))
def test_no_file_sits_at_an_old_path(old):
    # a file there would be a second copy the table hides (and a shim per module is what the
    # table replaces); the new module's file exists
    rel = Path(*old.split("."))
    assert not (SRC / rel.with_suffix(".py")).exists() and not (SRC / rel / "__init__.py").exists()
    spec = importlib.util.find_spec(MOVED[old])
    assert spec is not None and Path(spec.origin).is_file()


def test_old_names_in_a_fresh_process():
    # before anything else imported the new modules: `import dipc.X` of an old name, a
    # `from dipc import X` and a plain attribute of the package
    tops = sorted(o.split(".", 1)[1] for o in MOVED if o.count(".") == 1)
    code = ("import importlib, sys\n"
            "import dipc\n"
            f"for name in {tops!r}:\n"
            "    mod = getattr(dipc, name)\n"
            "    assert importlib.import_module('dipc.' + name) is mod is sys.modules['dipc.' + name], name\n"
            "    assert mod.__name__ != 'dipc.' + name, name\n"
            "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**__import__("os").environ, "PYTHONPATH": str(SRC)}, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_an_unknown_name_still_fails():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("dipc.no_such_module")
    with pytest.raises(AttributeError, match="no_such_module"):
        dipc.no_such_module  # noqa: B018
    with pytest.raises(ImportError):
        exec("from dipc import no_such_module", {})


def test_a_patch_through_an_old_path_reaches_the_module_the_code_uses():
    old = next(o for o in sorted(MOVED) if o.count(".") == 1)
    new = importlib.import_module(MOVED[old])
    name = next(n for n in sorted(vars(new)) if not n.startswith("__"))
    sentinel = object()
    with mock.patch(f"{old}.{name}", sentinel):
        assert getattr(new, name) is sentinel
    assert getattr(new, name) is not sentinel


class _Pickled:
    pass


def test_a_pickle_naming_an_old_module_loads():
    # a pickle written before the move names the class by its old module: protocol 0 spells
    # it out as text, so the old file's bytes can be written here by hand
    old, new = next((o, n) for o, n in sorted(MOVED.items())
                    if any(isinstance(v, type) and v.__module__ == n
                           for v in vars(importlib.import_module(n)).values()))
    cls = next(v for _, v in sorted(vars(importlib.import_module(new)).items())
               if isinstance(v, type) and v.__module__ == new)
    data = f"c{old}\n{cls.__qualname__}\np0\n.".encode()
    assert pickle.loads(data) is cls


def test_every_module_of_the_package_imports():
    # a relative import written for a module's old place (``from .errors import …`` in a file
    # that now sits one folder deeper) fails only when that module is imported: import them all
    # (a missing optional extra is not this test's business)
    pkg = Path(dipc.__file__).resolve().parent
    names = sorted(".".join(("dipc", *p.relative_to(pkg).with_suffix("").parts)).removesuffix(".__init__")
                   for p in pkg.rglob("*.py") if "__pycache__" not in p.parts
                   and p.name != "__main__.py")   # those run a command when imported
    broken = []
    for name in names:
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if (exc.name or "").startswith("dipc"):
                broken.append(f"{name}: {exc}")
        except ImportError as exc:
            broken.append(f"{name}: {exc}")
    assert not broken, broken


def test_every_relative_import_names_a_module_that_exists():
    # the import test above runs only the module-level imports; a relative import inside a
    # function (``from .core.registry import plant`` in a body of a moved file) fails only when
    # that function runs: resolve every relative ``from`` in the package's source statically
    import ast
    import importlib.util

    pkg = Path(dipc.__file__).resolve().parent
    broken = []
    for path in sorted(p for p in pkg.rglob("*.py") if "__pycache__" not in p.parts):
        parts = ("dipc", *path.relative_to(pkg).with_suffix("").parts)
        package = parts[:-1]            # an __init__'s package is its folder, like any module's
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.ImportFrom) and node.level):
                continue
            base = ".".join(package[:len(package) - node.level + 1])
            if node.module is None:     # ``from . import x``: x may be a name of the package
                continue
            full = f"{base}.{node.module}"
            if full not in MOVED and importlib.util.find_spec(full) is None:
                broken.append(f"{path.relative_to(pkg)}:{node.lineno}: {full}")
    assert not broken, broken
