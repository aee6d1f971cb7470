"""Sum a DIPC_COMPILE_LOG (see tests/conftest.py): numba's cold compiles per module, per test
file and per worker, and the modules compiled more than once (in two processes).

    python tests/_compile_log.py LOG [--tests]
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict


def main(path: str, per_test: bool = False) -> None:
    rows = [json.loads(line) for line in open(path, encoding="utf-8")]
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
    twice = [(k, len(p)) for k, p in seen.items() if len(p) > 1]
    if twice:
        print("\n-- compiled in more than one process")
        for (mod, func, _sig), n in sorted(twice):
            print(f"   {n}x {mod}.{func}")


if __name__ == "__main__":
    main(sys.argv[1], "--tests" in sys.argv[2:])
