"""numba's cache serves the package's kernels in a fresh process (issue 20/21).

Truth: numba's own bookkeeping. A compiled function that takes another compiled function as
an argument (the regressor's ``_tau_rows(mass_bias, …)``, the Python engine's call of the
loop's ``hold(…, rk4_step)``) gets a signature with the callee's dispatcher type in it, which
differs in every process: numba compiles it again each time and writes one more cache file
(a dozen beside the regressor after a day of test runs). So: no compiled function of the
package has such a signature after the regressor and the Python engine ran, and a fresh
process that builds the regressor this one built compiles nothing (``stats.cache_misses``
empty) and adds no cache file.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dipc
from dipc._util.jit import jit_disabled
from dipc.plants import regressor as R
from dipc.sim.runs import RunSettings, simulate_plant

pytestmark = pytest.mark.skipif(jit_disabled(), reason="numba's cache needs the compiler")

#: run in a fresh process: build one regressor, then report every compiled function of the
#: package that numba compiled there instead of loading it, and where the caches of the
#: functions it ran live
_FRESH = """
import json, os, sys
import numpy as np
from numba.core.registry import CPUDispatcher
from dipc.plants import regressor as R
bp = R.base_parameters("pendubot")
rng = np.random.default_rng(0)
q, qd, qdd = (rng.uniform(-1, 1, (5, 2)) for _ in range(3))
R.regressor(bp, dict(l1=0.3, l2=0.2, g=9.81, gr1=1.0, gr2=1.0, kf=100.0), q, qd, qdd)
used = {f"{name}.{k}": f for name, mod in list(sys.modules.items()) if name.startswith("dipc")
        for k, f in vars(mod).items() if isinstance(f, CPUDispatcher) and f.signatures}
missed = sorted(n for n, f in used.items() if sum(f.stats.cache_misses.values()))
# numba names a function's cache files "<file stem>.<qualname>-<line>.py3NN.*"
files = sorted({os.path.join(f.stats.cache_path, "%s.%s-%d." % (
    os.path.splitext(os.path.basename(f.py_func.__code__.co_filename))[0],
    f.py_func.__qualname__, f.py_func.__code__.co_firstlineno)) for f in used.values()})
print(json.dumps({"missed": missed, "caches": sorted({f.stats.cache_path for f in used.values()}),
                  "prefixes": files}))
"""


def _dispatchers():
    """(name, dispatcher) of every compiled function the loaded modules of the package hold."""
    from numba.core.registry import CPUDispatcher

    return [(f"{name}.{k}", f) for name, mod in list(sys.modules.items())
            if name.startswith("dipc") for k, f in vars(mod).items()
            if isinstance(f, CPUDispatcher)]


def _kept(name):
    return {k: v for k, v in dipc.plant(name).params.as_dict().items()
            if k.rstrip("0123456789") in R.KEPT_KINDS}


class _Zero:
    """A Python controller (no compiled form, so the Python engine runs it): no input."""

    mode_names = ("zero",)

    def __init__(self, m):
        self.m = m

    def __call__(self, t, measured):
        return np.zeros(self.m)


def test_no_compiled_function_of_the_package_takes_a_compiled_function_as_argument():
    from numba.core import types

    rng = np.random.default_rng(1)
    for name in ("dipc", "pendubot"):
        q, qd, qdd = (rng.uniform(-1, 1, (4, dipc.plant(name).n_state // 2)) for _ in range(3))
        R.regressor(R.base_parameters(name), _kept(name), q, qd, qdd)
    pl = dipc.plant("pendubot")
    simulate_plant(pl, _Zero(pl.n_input), np.array(pl.start, dtype=float), 0.02,
                   settings=RunSettings(control_rate=200.0, substeps=2))
    bad = [f"{n}{sig}" for n, f in _dispatchers() for sig in f.signatures
           if any(isinstance(a, (types.Dispatcher, types.FunctionType)) for a in sig)]
    assert not bad, bad


def test_a_fresh_process_loads_the_regressors_kernel_from_the_cache():
    rng = np.random.default_rng(2)
    q, qd, qdd = (rng.uniform(-1, 1, (3, 2)) for _ in range(3))
    R.regressor(R.base_parameters("pendubot"), _kept("pendubot"), q, qd, qdd)  # compiled: cached
    caches = {f.stats.cache_path for _, f in _dispatchers() if f.signatures}

    def files():
        return sorted(str(p) for c in caches for p in Path(c).glob("*.nb[ic]"))

    before = files()
    src = str(Path(dipc.__file__).resolve().parent.parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", _FRESH], env=env, capture_output=True,
                         text=True, check=True, timeout=300)
    fresh = json.loads(out.stdout.strip().splitlines()[-1])
    assert fresh["missed"] == [], fresh
    assert set(fresh["caches"]) <= caches

    def theirs(paths):  # only the files of the functions the fresh process ran: the other
        # test process of the suite (pytest-xdist) writes its own loops' files meanwhile
        return [p for p in paths if p.startswith(tuple(fresh["prefixes"]))]

    assert theirs(before) and theirs(files()) == theirs(before)
