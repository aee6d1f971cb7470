"""The documentation runs as written, and shows what its commands print.

Every ``console``/``bash``/``sh`` command and every ``python`` block of README.md, docs/*.md and
the docstrings of examples/*.py is run, each document on its own in a fresh folder, its blocks
in order; each output a document shows must be what its command prints now. Blocks that install
(``pip install``) are skipped, blocks marked ``<!-- docs-test: slow -->`` (full studies) and
``<!-- docs-test: xfail REASON -->`` run only with ``DIPC_DOCS_SLOW=1``. The conventions are in
tools/docblocks.py; ``python tools/refresh_doc_outputs.py`` writes the current outputs back.

Also: the files the docs' commands write are ignored by git, and no tracked file points at a
path outside the project (a clone has nothing next to it).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import docblocks  # noqa: E402
import refresh_doc_outputs  # noqa: E402

DOCS = [d for d in docblocks.documents() if docblocks.parse(d)]


def test_the_documents_are_found():
    names = {docblocks.rel(d) for d in DOCS}
    assert {"README.md", "docs/usage.md", "docs/studies.md", "examples/own_start_state.py"} <= names


@pytest.mark.parametrize("doc", DOCS, ids=docblocks.rel)
def test_document_runs_as_written(doc, tmp_path):
    _, problems, runner = docblocks.run_document(doc, tmp_path / "clone")
    assert not problems, (f"{len(problems)} problem(s); if only outputs changed, run "
                          f"{docblocks.REFRESH} and review the diff:\n\n"
                          + "\n\n".join(map(str, problems)))
    loose = docblocks.not_ignored(runner.created())
    assert not loose, f"the docs' commands write files git does not ignore (add to .gitignore): {loose}"


def test_every_mark_is_known_and_sits_on_a_block():
    for doc in docblocks.documents():
        lines = doc.read_text(encoding="utf-8").splitlines()
        for n, line in enumerate(lines):
            if not (line.lstrip().startswith("<!--") and "docs-test" in line):
                continue
            where = f"{docblocks.rel(doc)}:{n + 1}"
            m = re.match(r"^\s*<!--\s*docs-test:\s*(slow|xfail|needs)\b\s*(.*?)\s*-->\s*$", line)
            assert m, (f"{where}: a mark is <!-- docs-test: slow -->, <!-- docs-test: xfail WHY -->"
                       " or <!-- docs-test: needs MODULE -->")
            assert m.group(1) != "xfail" or m.group(2), f"{where}: an xfail mark says why"
            assert m.group(1) != "needs" or re.fullmatch(r"[\w.]+", m.group(2)), \
                f"{where}: a needs mark names one module"
            nxt = next((x for x in lines[n + 1:] if x.strip()), "")
            assert nxt.lstrip().startswith("```"), f"{where}: a mark goes right before a block"


# ---- the conventions themselves, on small documents ----------------------------------------

def _doc(tmp_path, text, name="doc.md"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _problems(doc, tmp_path, slow=False):
    folder = Path(tempfile.mkdtemp(dir=tmp_path)) / "clone"
    return docblocks.run_document(doc, folder, slow=slow)[1]


def test_a_stale_output_fails_and_the_refresh_writes_what_is_printed(tmp_path):
    doc = _doc(tmp_path, "# t\n\n```console\n$ echo 3 4 && echo five\n2 4\nfive\n$ echo ok\n```\n\n"
                         "```python\nx = 6 * 7\nprint(x)\n```\n\n```text\n41\n```\n\n"
                         "```python\nprint(x + 1)   # the namespace carries over\n```\n\n"
                         "```text\n43\n```\n")
    problems = _problems(doc, tmp_path)
    assert len(problems) == 2 and all(docblocks.REFRESH in str(p) for p in problems)
    assert "-2 4" in str(problems[0]) and "+3 4" in str(problems[0])
    changed, others = refresh_doc_outputs.refresh(doc, log=lambda *_: None)
    assert (changed, others) == (2, [])
    assert doc.read_text() == ("# t\n\n```console\n$ echo 3 4 && echo five\n3 4\nfive\n$ echo ok\n"
                               "```\n\n```python\nx = 6 * 7\nprint(x)\n```\n\n```text\n42\n```\n\n"
                               "```python\nprint(x + 1)   # the namespace carries over\n```\n\n"
                               "```text\n43\n```\n")
    assert _problems(doc, tmp_path) == []


def test_only_numbers_marked_with_a_tilde_may_differ(tmp_path):
    assert docblocks.matches(["done in ~1.5 s, 40 runs"], ["done in 12.25 s, 40 runs"])
    assert not docblocks.matches(["done in ~1.5 s, 40 runs"], ["done in 12.25 s, 41 runs"])
    assert not docblocks.matches(["done in 1.5 s"], ["done in 1.6 s"])
    assert not docblocks.matches(["done in ~1.5 s"], ["done in fast s"])
    # the refresh keeps the marks where the line still corresponds
    assert docblocks.refreshed(["run", "in ~1.5 s, 40 runs"], ["run", "in 2 s, 41 runs", "new"]) == [
        "run", "in ~2 s, 41 runs", "new"]


def test_a_failing_command_stops_the_document_unless_it_shows_an_error(tmp_path):
    doc = _doc(tmp_path, "```console\n$ dipc simulate --k3 2000\ndipc: error: old message\n"
                         "$ dipc simulate --duration -1\n$ echo never reached\nx\n```\n")
    problems = _problems(doc, tmp_path)
    assert len(problems) == 2, problems
    assert "old message" in str(problems[0])          # a shown refusal is compared, not failed
    assert "exit status 2" in str(problems[1]) and "duration" in str(problems[1])
    assert "never reached" not in "\n".join(map(str, problems))


def test_install_blocks_are_skipped_and_marks_are_honoured(tmp_path):
    doc = _doc(tmp_path, "```bash\npip install no-such-package-dipc && false\n```\n\n"
                         "<!-- docs-test: xfail needs a cluster -->\n```sh\nfalse\n```\n\n"
                         "<!-- docs-test: slow -->\n```sh\nfalse\n```\n")
    assert _problems(doc, tmp_path) == []
    # with DIPC_DOCS_SLOW=1 the xfail block fails as it should, and the slow block runs
    assert [str(p) for p in _problems(doc, tmp_path, slow=True)] == [f"{doc}:12: exit status 1:\n"]
    fixed = _doc(tmp_path, "<!-- docs-test: xfail needs a cluster -->\n```sh\ntrue\n```\n", "f.md")
    assert "remove its" in str(_problems(fixed, tmp_path, slow=True))
    # a block that needs a module runs where it imports and is skipped where it does not
    needs = _doc(tmp_path, "<!-- docs-test: needs no_such_module_dipc -->\n```sh\nfalse\n```\n\n"
                           "<!-- docs-test: needs json -->\n```sh\nfalse\n```\n", "n.md")
    assert [str(p) for p in _problems(needs, tmp_path)] == [f"{needs}:8: exit status 1:\n"]


def test_example_docstrings_are_documents_too(tmp_path):
    script = _doc(tmp_path, '"""An example.\n\n    $ python -c "print(2 + 2)"\n    5\n\nMore text.\n"""\n',
                  "ex.py")
    assert "-5" in str(_problems(script, tmp_path))
    refresh_doc_outputs.refresh(script, log=lambda *_: None)
    assert script.read_text().splitlines()[3] == "    4"
    assert _problems(script, tmp_path) == []


def test_the_data_folder_substitution_runs_in_process_as_bash_expands_it(tmp_path, monkeypatch):
    """``$(python -m dipc.data)``, quoted or not, is expanded here and the line run in this
    process; what it prints is what a real ``bash -c`` of the same line prints. Any other
    substitution, or the form in single quotes, still goes to bash."""
    words = "import sys\nprint(sys.argv[1:])\n"
    data = "$(python -m dipc.data)"
    here = [f'python words.py "{data}/c1 model.yml" {data}/x.csv "q\\"{data}\\"" {data}',
            f'dipc identify "{data}/no such.csv" --plant double_pendulum --out x.yml']
    there = [f"python words.py '{data}' \"$(python -m dipc.data | tr a-z A-Z)\""]
    truth = docblocks.Runner(tmp_path / "bash" / "clone")
    (truth.folder / "words.py").write_text(words)
    real_run = subprocess.run
    bash = [real_run(["bash", "-c", ln], cwd=truth.folder, env=truth.env, text=True,
                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT) for ln in here + there]
    assert bash[0].returncode == 0 and "c1 model.yml" in bash[0].stdout
    assert bash[1].returncode == 2 and "no such.csv" in bash[1].stdout
    console = "".join(f"$ {ln}\n{r.stdout}" for ln, r in zip(here + there, bash, strict=True))
    doc = _doc(tmp_path, f"```python\nopen('words.py', 'w').write({words!r})\n```\n\n"
                         f"```console\n{console}```\n")
    calls = []
    monkeypatch.setattr(subprocess, "run", lambda args, **kw: calls.append(args) or real_run(args, **kw))
    blocks, problems, _ = docblocks.run_document(doc, tmp_path / "clone")
    assert problems == []
    assert calls == [["bash", "-c", ln] for ln in there]       # the others ran in this process
    steps = blocks[1].steps
    assert [st.rc for st in steps] == [r.returncode for r in bash]
    assert [st.actual for st in steps] == [docblocks._clean(r.stdout.splitlines()) for r in bash]
    # a folder bash would split or glob unquoted goes to bash; quoted, it is one word
    monkeypatch.setattr(docblocks, "_data_folder", lambda: '/a b/"c*')
    assert docblocks._expand_data(f"dipc x {data}/y") is None
    assert docblocks._expand_data(f'dipc x "{data}/y"') == 'dipc x "/a b/\\"c*/y"'


# ---- a clone is self-contained ------------------------------------------------------------

#: shared files only the lead edits; each still holds a reference to ../shared that the lead
#: replaces on merge (see the h-docs report) — then delete its entry here
AWAITING_LEAD: set[str] = set()
_OUTSIDE = re.compile(r"(?<![\w.])(?:\.\./)+[\w.\-/]*|/work/[\w.\-/]*")


def _tracked() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True)
    return out.stdout.splitlines()


def _prose(path: Path, text: str):
    """(line number, text) of what a file says to its reader: every line of a document, the
    comments and docstrings of Python code (string data in code, such as a path a test feeds
    in to check that it is refused, is not a reference)."""
    if path.suffix != ".py":
        yield from enumerate(text.splitlines(), 1)
        return
    import ast
    import io
    import tokenize
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type == tokenize.COMMENT:
            yield tok.start[0], tok.string
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                for k, line in enumerate(body[0].value.value.splitlines()):
                    yield body[0].lineno + k, line


def test_no_tracked_file_refers_to_a_path_outside_the_project():
    root = ROOT.resolve()
    found = {}
    for name in _tracked():
        if name == "tests/test_docs.py":       # this file spells the patterns out
            continue
        path = ROOT / name
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
            continue
        if not _OUTSIDE.search(text):   # its prose is part of its text: nothing to parse
            continue
        for n, line in _prose(path, text):
            for m in _OUTSIDE.finditer(line):
                target = (path.parent / m.group()).resolve() if m.group().startswith("..") else None
                if target is None or root not in (target, *target.parents) or not target.exists():
                    found.setdefault(name, []).append(f"{name}:{n}: {m.group()}")
    for name in AWAITING_LEAD:
        assert name in found, f"{name} no longer refers outside: delete it from AWAITING_LEAD"
    rest = [hit for name, hits in found.items() if name not in AWAITING_LEAD for hit in hits]
    assert not rest, ("tracked files point outside the project, which a clone does not have "
                      "(cite docs/errata.md or the project's own text):\n" + "\n".join(rest))


def test_errata_names_a_guard_test_that_exists_for_every_item():
    """docs/errata.md: items 1–10, each naming at least one test (file::name) that exists."""
    text = (ROOT / "docs" / "errata.md").read_text(encoding="utf-8")
    items = re.split(r"^### (\d+)\. ", text, flags=re.M)[1:]
    numbers = [int(n) for n in items[::2]]
    assert numbers == list(range(1, 11)), numbers
    for n, body in zip(numbers, items[1::2], strict=True):
        guards = re.findall(r"`(tests/[\w/]+\.py)::(\w+)`", body)
        assert guards, f"errata item {n} names no guard test"
        for path, name in guards:
            source = (ROOT / path).read_text(encoding="utf-8")
            assert re.search(rf"^def {name}\(", source, flags=re.M), f"item {n}: {path}::{name} missing"


def test_in_process_commands_see_what_a_new_process_would(tmp_path):
    """Warnings are shown (as in a new process, whatever pytest's filters), progress
    lines rewritten with a carriage return show their last version, and handlers come back."""
    import signal
    before = signal.getsignal(signal.SIGTERM)
    doc = _doc(tmp_path, "```python\nimport signal, sys, warnings\n"
                         "for _ in range(2):\n    warnings.warn('careful', UserWarning)\n"
                         "sys.stderr.write('10 %\\r50 %\\r100 %\\n')\n"
                         "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n```\n")
    blocks, problems, _ = docblocks.run_document(doc, tmp_path / "clone")
    assert problems == []
    out = blocks[0].steps[0].actual
    assert [ln for ln in out if "UserWarning: careful" in ln] and out[-1] == "100 %", out
    assert signal.getsignal(signal.SIGTERM) == before


def test_file_excerpts_in_the_docs_are_in_the_file():
    """A ```toml block headed '# examples/NAME.toml' shows lines of that file, unchanged."""
    checked = 0
    for doc in docblocks.documents():
        if doc.suffix != ".md":
            continue
        text = doc.read_text(encoding="utf-8")
        for m in re.finditer(r"```toml\n# (examples/\S+\.toml)\n(.*?)```", text, flags=re.S):
            lines = set((ROOT / m.group(1)).read_text(encoding="utf-8").splitlines())
            for line in m.group(2).splitlines():
                assert not line.strip() or line in lines, f"{docblocks.rel(doc)}: {line!r} is not in {m.group(1)}"
            checked += 1
    assert checked >= 1


def test_readme_reproduction_table_is_what_the_paper_run_gives():
    """The README's 'Does it reproduce the paper?' table, against the paper's run (numbers as
    printed there, to the digits shown). If the controller changes, update the table."""
    import dipc
    import dipc.metrics
    m = dipc.metrics.summary(dipc.default_scenario().run())
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\| ([^|]+?) \| [^|]+ \| ([^|]+?) \|$", text, flags=re.M))

    def shown(row):
        return re.findall(r"[\d.]+", rows[row])

    assert shown("E2 ≈ E2T, pumping stops") == [f"{m['t_pump_end']:.3f}"]
    assert shown("LQR engaged") == [f"{m['t_balance']:.3f}"]
    assert shown("peak cart force") == [f"{m['max_abs_u1']:.0f}"]
    assert shown("peak joint torque") == [f"{m['max_abs_u2']:.0f}"]
    travel = shown("cart travel")
    assert travel[0] == f"{m['max_abs_x']:.2g}" and m["max_abs_x_before_balance"] < 1e-6, (travel, m)
