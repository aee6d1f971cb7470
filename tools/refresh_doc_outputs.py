"""Write what the documented commands print now into the outputs the documents show.

    python tools/refresh_doc_outputs.py                     # README.md, docs/*.md, examples/*.py
    python tools/refresh_doc_outputs.py docs/usage.md       # some documents only
    DIPC_DOCS_SLOW=1 python tools/refresh_doc_outputs.py    # also the blocks marked slow

Runs each document as tests/test_docs.py does (a fresh folder each, blocks in order; the
conventions are in tools/docblocks.py) and replaces every shown output that differs from what
its command printed. A number shown as ``~12.3`` stays marked; a command shown without output
stays so; blocks not run (slow without DIPC_DOCS_SLOW=1, xfail, installs) keep their text.
A command that fails (and does not show an error on purpose) is reported, its output left as it
is, and the document's later blocks are not run; the exit status is then 1. Review the changes
with ``git diff`` before committing them.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import docblocks  # noqa: E402


def refresh(doc: Path, slow: bool | None = None, log=print) -> tuple[int, list[str]]:
    """Refresh one document in place; return (outputs changed, problems that are not stale
    outputs)."""
    doc = Path(doc).resolve()
    folder = docblocks.tmp_folder("dipc-docs-")
    try:
        blocks, problems, _ = docblocks.run_document(doc, folder, slow=slow, log=None)
    finally:
        shutil.rmtree(folder.parent, ignore_errors=True)
    lines = doc.read_text(encoding="utf-8").splitlines()
    edits = []
    for block in blocks:
        if block.mark == "xfail":
            continue
        for step in block.steps:
            if step.shown is None or step.actual is None:
                continue
            error_shown = any("error" in s.lower() for s in step.shown)
            if step.rc != 0 and not error_shown:
                continue
            new = docblocks.refreshed(step.shown, step.actual)
            if new == docblocks._clean(step.shown):
                continue
            if doc.suffix == ".py" and any("\\" in x or '"""' in x or not x.strip() for x in new):
                problems.append(docblocks.Problem(block, step, "the new output cannot go into a "
                                                  "docstring (a blank line, a backslash or "
                                                  "triple quotes): shorten the command's output"))
                continue
            edits.append((step.out_span, [(step.indent + x) if x else "" for x in new]))
            log(f"{docblocks.rel(doc)}:{step.line}: {(step.code.splitlines() or [''])[0][:70]}")
            log("    " + docblocks.diff(step.shown, step.actual).replace("\n", "\n    "))
    for (start, end), new in sorted(edits, key=lambda e: e[0][0], reverse=True):
        lines[start:end] = new
    if edits:
        doc.write_text("\n".join(lines) + "\n", encoding="utf-8")
    others = [str(p) for p in problems if "shown output differs" not in p.message]
    return len(edits), others


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("docs", nargs="*", type=Path, help="documents (default: all of them)")
    args = ap.parse_args(argv)
    docs = args.docs or docblocks.documents()
    status = 0
    for doc in docs:
        changed, problems = refresh(doc)
        print(f"{docblocks.rel(doc)}: {changed} output(s) refreshed")
        for p in problems:
            print(f"  PROBLEM {p}")
            status = 1
    return status


if __name__ == "__main__":
    raise SystemExit(main())
