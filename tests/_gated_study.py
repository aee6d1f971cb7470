"""``dipc study`` in a subprocess whose one worker runs a chunk only when the test hands it a token.

The interruption test needs an exact number of finished chunks on disk when it interrupts or
kills the client; timing alone cannot give that on a fast machine (a chunk takes milliseconds).
The test drops files ``tok-N`` into the folder ``$DIPC_TEST_GATE``; before each chunk the worker
claims one by renaming it (atomic), so exactly as many chunks finish as tokens were given.

Run as ``python tests/_gated_study.py STUDY --out OUT --quiet``: the same as ``dipc study STUDY
--out OUT --quiet`` (through the ``dipc`` command, so its messages are what a user sees).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path


def gated_chunk(task):
    """run_chunk, once a token has been claimed from ``$DIPC_TEST_GATE``."""
    from dipc.studies.runner import run_chunk

    gate = Path(os.environ["DIPC_TEST_GATE"])
    while True:
        for tok in sorted(gate.glob("tok-*")):
            try:
                os.rename(tok, gate / ("used-" + tok.name[4:]))
            except OSError:
                continue
            return run_chunk(task)
        time.sleep(0.01)


if __name__ == "__main__":
    import _gated_study  # this file as an importable module, so the worker can unpickle the fn
    from dipc import cli
    from dipc.studies import executors

    class GatedExecutor(executors.LocalExecutor):
        def run(self, fn, tasks, on_result):
            return super().run(_gated_study.gated_chunk, tasks, on_result)

    executors.make_executor = lambda *a, **k: GatedExecutor(workers=1)
    cli.main(["study", *sys.argv[1:]])
