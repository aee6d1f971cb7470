"""Instruction counts of the compiled closed loop: the paper's 8 s swing-up, the loop alone.

Wall time on a shared 2-core machine moves by tens of percent; instruction counts under
valgrind do not, so they decide between variants of the loop (then ``vs_release.py`` confirms
with time). Run the workload under callgrind, counting only inside numba's compiled calls and
splitting the counts at each ``os.getppid()`` (one marker before and after the timed runs)::

    FEAT=$(python -c "import llvmlite.binding as ll; ll.initialize_native_target(); \\
                      print(ll.get_host_cpu_features().flatten())")
    export NUMBA_CPU_NAME=$(python -c "import llvmlite.binding as ll; \\
                      ll.initialize_native_target(); print(ll.get_host_cpu_name())")
    export NUMBA_CPU_FEATURES=$FEAT NUMBA_CACHE_DIR=/tmp/nc-ir DIPC_LOOP_CACHE=/tmp/lc-ir
    python benchmarks/loop_instructions.py 2          # compile natively first
    valgrind --tool=callgrind --collect-atstart=no '--toggle-collect=*call_cfunc*' \\
        --dump-before=getppid --callgrind-out-file=/tmp/ir.out \\
        "$(python -c 'import sys; print(sys.executable)')" benchmarks/loop_instructions.py 2
    grep ^summary /tmp/ir.out.2                        # the 2 timed runs

The CPU is pinned because valgrind reports a CPU of its own: numba would miss its cache and
compile under valgrind (half an hour). With ``PYTHONPATH`` at a 0.1.0 tree (``git archive
v0.1.0 src``) the same script counts 0.1.0's ``run_supervised``. Measured 2026-12-17 (znver1):
0.1.0 17.02M instructions per run; this loop before the speed pass 17.44M, after it 17.00M.
"""

from __future__ import annotations

import os
import sys

import numpy as np

import dipc


def workload():
    """A function running the paper's 8 s swing-up on the compiled loop, outputs preallocated."""
    c = dipc.SwingUpController(dipc.PAPER)
    cfg, n = dipc.SimConfig(), 8000
    s0, noise = np.asarray(dipc.PAPER_START, dtype=float), np.zeros((0, 6))
    rows = n + 2
    rec = (np.empty(rows), np.empty((rows, 6)), np.empty((rows, 2)), np.empty(rows, np.int64))
    pa = dipc.PAPER.as_array()
    try:
        from dipc import loop
        from dipc.core.registry import plant
    except ImportError:  # 0.1.0
        from dipc import _sim_core as sc

        metrics = np.empty(sc.N_METRICS)

        def go():
            c.reset()
            return sc.run_supervised(pa, c._p, c.cfg, c.K, c.P, c.memory, s0, n, cfg.dt,
                                     cfg.substeps, cfg.u1_max, cfg.u2_max, cfg.rail, -np.inf,
                                     np.inf, noise, 0, 1, *rec, metrics)
        return go
    pl = plant("dipc")
    k = c.compiled()
    mod = loop.loop_module(pl.kernels, k)
    lo, hi, why = pl.box(cfg.rail, {"joint1": cfg.th1_limits})
    target, tol, angle, act = loop._spec_arrays(pl)
    slots = k.metric_slots()
    rig = loop._rig_block(pl, None, pa)   # no rig: the loop's own empty blocks
    um = np.array([cfg.u1_max, cfg.u2_max])
    outs = (np.empty(2), np.empty(6), np.empty(6), np.empty(6), np.empty(mod.N_SCALARS),
            np.empty(slots.shape[0]))

    def go():
        c.reset()
        return mod.run((pa, s0, um, lo, hi, why, target, tol, angle, act),
                       (k.config, k.memory, k.mode_slot, k.catch_mode, k.stop_slot, slots),
                       (noise, 0, *rig),
                       (n, cfg.dt, cfg.substeps, 1), (*rec, *outs))
    return go


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    runs = int(argv[0]) if argv else 2
    go = workload()
    go()  # compiled (or loaded) and warm
    os.getppid()  # marker: callgrind dumps here (--dump-before=getppid)
    for _ in range(runs):
        nrec = go()
    os.getppid()
    print(f"{runs} runs of {nrec} samples")
    return 0


if __name__ == "__main__":
    sys.exit(main())
