"""The modules that moved into sub-packages (issue 20), and their old import paths kept working.

:data:`MOVED` is the one table, old module name → new module name. A finder at the front of
``sys.meta_path`` answers an old name with the very module object of its new name (so
``import dipc.batch``, ``from dipc.control import …`` through an old path, ``mock.patch(
"dipc.rig.X")``, pickles that name an old module and spawn-started workers all reach the one
module), and :func:`package_getattr` gives ``dipc.batch`` and ``from dipc import plot`` without
an import first. A name not in the table is left to Python's own finders (an unknown name still
fails as before). One table instead of a shim file per old path: a file at the old path would
turn each move into a change plus an addition, and git could no longer carry edits across it.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys

#: old module name → new module name (every old path of a moved module; nothing else)
MOVED = {
    "dipc._click": "dipc._util.click_guard",
    "dipc._control_core": "dipc.controllers.albahkali._core",
    "dipc._jit": "dipc._util.jit",
    "dipc._outdir": "dipc._util.outdir",
    "dipc._physics": "dipc.plants.dipc._physics",
    "dipc._progress": "dipc._util.progress",
    "dipc._sim_core": "dipc.sim._core",
    "dipc._threads": "dipc._util.threads",
    "dipc._values": "dipc._util.values",
    "dipc.animate": "dipc.analysis.animate",
    "dipc.batch": "dipc.sim.batch",
    "dipc.control": "dipc.controllers.albahkali.control",
    "dipc.controllers._albahkali_kernels": "dipc.controllers.albahkali._compiled",
    "dipc.criteria": "dipc.analysis.criteria",
    "dipc.dfki": "dipc.benchmark.dfki",
    "dipc.dfki_files": "dipc.hardware.dfki_files",
    "dipc.export": "dipc.plants.dipc.export",
    "dipc.identify": "dipc.hardware.identify",
    "dipc.logs": "dipc.hardware.logs",
    "dipc.metrics": "dipc.analysis.metrics",
    "dipc.model": "dipc.plants.dipc.model",
    "dipc.params": "dipc.plants.dipc.params",
    "dipc.plant_scenario": "dipc.sim.plant_scenario",
    "dipc.plants._dipc_kernels": "dipc.plants.dipc.kernels",
    "dipc.plot": "dipc.analysis.plot",
    "dipc.realtime": "dipc.sim.realtime",
    "dipc.replay": "dipc.hardware.replay",
    "dipc.report": "dipc.paper.report",
    "dipc.rig": "dipc.sim.rig",
    "dipc.runs": "dipc.sim.runs",
    "dipc.trajectory": "dipc.sim.trajectory",
}


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old name of :data:`MOVED` and loads it as the new module (the same object)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def exec_module(self, module):
        # the import system returns what sys.modules holds under the name after this call
        sys.modules[module.__name__] = importlib.import_module(MOVED[module.__name__])


if not any(isinstance(f, _Alias) for f in sys.meta_path):
    sys.meta_path.insert(0, _Alias())


def package_getattr(package: str):
    """A module ``__getattr__`` for ``package``: an old submodule name as an attribute."""

    def __getattr__(name: str):
        old = f"{package}.{name}"
        if old in MOVED:
            return importlib.import_module(old)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
