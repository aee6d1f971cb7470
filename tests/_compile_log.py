"""Sum a DIPC_COMPILE_LOG (see tests/conftest.py): numba's cold compiles per module, per test
file and per worker, and the modules compiled more than once (in two processes).

    python tests/_compile_log.py LOG [--tests]
    python tests/_compile_log.py LOG --files   # wall s per test file, heaviest first (LOG.tests)

The second form also gives the makespan of two processes taking the files in pytest-xdist's
order (--dist loadfile: most tests first) against heaviest first: what a schedule could win.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict


def main(path: str, per_test: bool = False) -> None:
    rows = [json.loads(line) for line in open(path, encoding="utf-8")]
    loads = [r for r in rows if "load" in r]
    rows = [r for r in rows if "load" not in r]
    users = defaultdict(set)     # rendered module -> the test files that compiled or loaded it
    for r in rows + loads:
        if r["module"].startswith("dipc_"):
            users[r["module"]].add(r["test"].split("::")[0].removeprefix("tests/"))
    by_mod, by_file, by_worker, by_test = (defaultdict(float) for _ in range(4))
    seen = defaultdict(set)
    for r in rows:
        mod = r["module"]
        by_mod[mod] += r["excl"]
        by_file[r["test"].split("::")[0]] += r["excl"]
        by_worker[r["worker"]] += r["excl"]
        by_test[r["test"]] += r["excl"]
        seen[(mod, r["func"], r["sig"])].add(r["pid"])
    loops = sorted(m for m in by_mod if m.startswith("dipc_"))
    print(f"{len(rows)} compiles, {sum(by_mod.values()):.0f} s; {len(loops)} rendered modules; "
          f"{sum(len(p) > 1 for p in seen.values())} functions compiled in more than one process")
    for title, table in (("worker", by_worker), ("module", by_mod), ("test file", by_file)) + (
            (("test", by_test),) if per_test else ()):
        print(f"\n-- per {title} (s)")
        for k, v in sorted(table.items(), key=lambda kv: -kv[1]):
            if v >= 0.5:
                print(f"{v:8.1f}  {k}")
    print(f"\n-- rendered modules: compile s, the files that use them ({len(loads)} cache loads, "
          f"{sum(r['load'] for r in loads):.0f} s)")
    for mod in sorted(users, key=lambda m: -by_mod.get(m, 0.0)):
        print(f"{by_mod.get(mod, 0.0):8.1f}  {mod}: {' '.join(sorted(users[mod]))}")
    twice = [(k, len(p)) for k, p in seen.items() if len(p) > 1]
    if twice:
        print("\n-- compiled in more than one process")
        for (mod, func, _sig), n in sorted(twice):
            print(f"   {n}x {mod}.{func}")


def _makespan(order, cost, workers=2):
    """When the last of ``workers`` processes ends, each taking the next file when it is free."""
    ends = [0.0] * workers
    for f in order:
        i = ends.index(min(ends))
        ends[i] += cost[f]
    return max(ends)


def files(path: str) -> None:
    rows = [json.loads(line) for line in open(path + ".tests", encoding="utf-8")]
    cost, count = defaultdict(float), defaultdict(int)
    for r in rows:
        f = r["test"].split("::")[0]
        cost[f] += r["wall"]
        count[f] += 1
    heavy = sorted(cost, key=lambda f: -cost[f])
    by_count = sorted(cost, key=lambda f: -count[f])
    print(f"{sum(cost.values()):.0f} s in {len(cost)} files; two processes: "
          f"{_makespan(by_count, cost):.0f} s in pytest-xdist's order (most tests first), "
          f"{_makespan(heavy, cost):.0f} s heaviest first")
    for f in heavy:
        print(f"{cost[f]:8.1f}  {count[f]:4d}  {f}")


if __name__ == "__main__":
    if "--files" in sys.argv[2:]:
        files(sys.argv[1])
    else:
        main(sys.argv[1], "--tests" in sys.argv[2:])
