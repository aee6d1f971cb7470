"""Run the commands and code of the project's documentation and compare the outputs it shows.

Used by ``tests/test_docs.py`` (which fails when a shown output is stale) and by
``tools/refresh_doc_outputs.py`` (which writes the outputs the commands print back into the
documents). Both read the documents the same way:

Documents
    ``README.md``, ``docs/*.md`` and the module docstrings of ``examples/*.py``. Each document
    runs on its own, in a fresh temporary folder that holds a copy of ``examples/`` and
    ``benchmarks/`` (what a clone has next to the docs), its blocks in order.

Blocks
    * ````console````: a line starting with ``$`` and a space is a command; the lines after it,
      up to the next command, are the output it prints (stdout and stderr together, as on a
      terminal). A command with no lines after it is run, its output not compared; to show it,
      put any line under the command and run the refresh.
    * ````bash```` and ````sh````: each line is a command (blank lines and ``#`` comments
      aside); outputs are not shown, so not compared.
    * ````python````: executed in one namespace per document, in order. A ````text```` block
      right after it (nothing but blank lines between) is what the block prints.
    * In an example's docstring, a line ``    $ COMMAND`` (four spaces) is a command and the
      indented lines right after it are its output, as in a console block.
    * A block that installs (``pip install``) is skipped: it would change the environment under
      test.

    A command must exit with status 0, unless its shown output contains "error" (the doc shows
    a refusal on purpose; the output is then compared as usual).

Shown outputs
    Compared line by line (trailing spaces ignored) with what the command prints. The one
    normalized field: a number written with a leading ``~`` (``in ~12.3 s``) stands for any
    number. Use it only for what changes from run to run or machine to machine (timings, the
    number of worker processes), never for a result.

Marks (an HTML comment on the line just before a block's opening fence)
    * ``<!-- docs-test: slow -->``: a long-running block (a full study); run only when the
      environment variable ``DIPC_DOCS_SLOW=1`` is set.
    * ``<!-- docs-test: xfail REASON -->``: cannot run as written here (REASON says why, e.g.
      a Dask cluster); run only with ``DIPC_DOCS_SLOW=1``, and then it must fail.
    * ``<!-- docs-test: needs MODULE -->``: needs an optional package that CI does not install
      (stable-baselines3, which pulls PyTorch): run where ``MODULE`` imports, skipped elsewhere.

``dipc COMMAND`` runs the project's console entry point in this process (the same function the
installed ``dipc`` script calls, so it tests this source tree, and each command costs no
interpreter start-up); ``python SCRIPT.py ARGS`` runs the script in this process as
``__main__``; anything else (pipes, ``&&``, other programs) runs in ``bash`` with ``dipc`` and
``python`` meaning this interpreter and this source tree. ``> FILE`` after a ``dipc`` or
``python`` command is handled in-process too, and so is the one command substitution the docs
use, ``$(python -m dipc.data)`` (the shipped data's folder; quoted or not, as bash expands it).
"""

from __future__ import annotations

import ast
import contextlib
import difflib
import io
import os
import re
import runpy
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import traceback
import types
import warnings
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: what a document's fresh folder gets a copy of (a clone has them next to the docs)
COPIED = ("examples", "benchmarks")
COPY_IGNORE = shutil.ignore_patterns("__pycache__", "results", "*.pyc")
SLOW_ENV = "DIPC_DOCS_SLOW"
REFRESH = "python tools/refresh_doc_outputs.py"

NUM = r"[-+]?(?:\d[\d,]*(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_MARKED = re.compile(r"~(" + NUM + ")")
_NUM = re.compile(NUM)
_MARK = re.compile(r"^\s*<!--\s*docs-test:\s*(slow|xfail|needs)\b\s*(.*?)\s*-->\s*$")
_FENCE = re.compile(r"^(\s*)```+\s*([\w+-]*)")
_SHELL_OPS = set("|&;<>()")


def slow_enabled() -> bool:
    return os.environ.get(SLOW_ENV, "") not in ("", "0")


# ---------------------------------------------------------------------------------- the model

@dataclass
class Step:
    """One thing to run: a command line or a python block, with the output the doc shows."""

    kind: str                      # "command" or "python"
    code: str
    line: int                      # 1-based line in the document, for messages
    shown: list[str] | None        # the shown output; None: not compared
    out_span: tuple[int, int] | None = None   # 0-based [start, end) lines of the shown output
    indent: str = ""               # prefix of each shown output line (docstrings)
    actual: list[str] | None = None
    rc: int | None = None


@dataclass
class Block:
    doc: Path
    lang: str
    line: int                      # 1-based line of the opening fence
    steps: list[Step] = field(default_factory=list)
    mark: str | None = None        # "slow", "xfail" or "needs"
    reason: str = ""
    installs: bool = False

    def where(self) -> str:
        return f"{rel(self.doc)}:{self.line}"


def rel(path: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def documents(root: Path = ROOT) -> list[Path]:
    """Every document whose blocks are run: README.md, docs/*.md, examples/*.py."""
    return ([root / "README.md"] + sorted((root / "docs").glob("*.md"))
            + sorted((root / "examples").glob("*.py")))


# ---------------------------------------------------------------------------------- parsing

def parse(doc: Path, lines: list[str] | None = None) -> list[Block]:
    if lines is None:
        lines = Path(doc).read_text(encoding="utf-8").splitlines()
    if Path(doc).suffix == ".py":
        return _parse_docstring(doc, lines)
    return _parse_markdown(doc, lines)


def _parse_markdown(doc: Path, lines: list[str]) -> list[Block]:
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang = m.group(1), m.group(2).lower()
        j = i + 1
        while j < len(lines) and not lines[j].strip().startswith("```"):
            j += 1
        body = [ln[len(indent):] if ln.startswith(indent) else ln.lstrip() for ln in lines[i + 1:j]]
        block = Block(doc, lang, i + 1)
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        if k >= 0 and (mm := _MARK.match(lines[k])):
            block.mark, block.reason = mm.group(1), mm.group(2)
        block.installs = any(re.search(r"\bpip3? install\b", ln) for ln in body)
        if lang == "console":
            block.steps = _console_steps(body, i + 1, indent)
        elif lang in ("bash", "sh", "shell"):
            block.steps = [Step("command", ln.strip(), i + 2 + n, None)
                           for n, ln in enumerate(body)
                           if ln.strip() and not ln.strip().startswith("#")]
        elif lang == "python":
            step = Step("python", "\n".join(body) + "\n", i + 2, None)
            block.steps = [step]
            # a ```text block right after it is what it prints
            k = j + 1
            while k < len(lines) and not lines[k].strip():
                k += 1
            if k < len(lines) and (t := _FENCE.match(lines[k])) and t.group(2).lower() == "text":
                e = k + 1
                while e < len(lines) and not lines[e].strip().startswith("```"):
                    e += 1
                step.shown = [ln.rstrip() for ln in lines[k + 1:e]]
                step.out_span = (k + 1, e)
                step.indent = t.group(1)
        else:
            i = j + 1
            continue
        blocks.append(block)
        i = j + 1
    return blocks


def _console_steps(body: list[str], fence_line: int, indent: str) -> list[Step]:
    steps: list[Step] = []
    for n, ln in enumerate(body):
        at = fence_line + n        # 0-based index of this body line in the document
        if ln.startswith("$ "):
            steps.append(Step("command", ln[2:].strip(), at + 1, None, (at + 1, at + 1), indent))
        elif steps:
            st = steps[-1]
            st.shown = (st.shown or []) + [ln.rstrip()]
            st.out_span = (st.out_span[0], at + 1)
        elif ln.strip():
            raise ValueError(f"line {at + 1}: a console block must start with a '$ ' command")
    for st in steps:
        while st.shown and not st.shown[-1]:
            st.shown.pop()
            st.out_span = (st.out_span[0], st.out_span[1] - 1)
        if st.shown == []:
            st.shown = None
    return steps


def _parse_docstring(doc: Path, lines: list[str]) -> list[Block]:
    tree = ast.parse("\n".join(lines))
    node = tree.body[0] if tree.body else None
    if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str)):
        return []
    first, last = node.lineno - 1, node.end_lineno - 1
    block = Block(doc, "console", node.lineno)
    i = first
    while i <= last:
        ln = lines[i]
        if ln.startswith("    $ "):
            st = Step("command", ln[6:].strip(), i + 1, None, (i + 1, i + 1), "    ")
            j = i + 1
            while (j <= last and lines[j].startswith("    ") and not lines[j].startswith("    $ ")
                   and lines[j].strip() and not lines[j].strip().endswith('"""')):
                j += 1
            if j > i + 1:
                st.shown = [x[4:].rstrip() for x in lines[i + 1:j]]
                st.out_span = (i + 1, j)
            block.steps.append(st)
            i = j
        else:
            i += 1
    return [block] if block.steps else []


# ---------------------------------------------------------------------------------- comparing

def _line_pattern(shown: str) -> re.Pattern:
    parts, pos = [], 0
    for m in _MARKED.finditer(shown):
        parts.append(re.escape(shown[pos:m.start()]))
        parts.append("~?" + NUM)
        pos = m.end()
    parts.append(re.escape(shown[pos:]))
    return re.compile("".join(parts))


_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


#: a progress line (dipc._progress.Progress in line mode): when it appears depends on how fast
#: the machine is, so it is neither shown nor compared
_PROGRESS = re.compile(r"^[a-z][a-z ]*(…| \d+/\d+ \(\d+%\)) \d+\.\d s$")


def _clean(lines: list[str]) -> list[str]:
    """What a terminal would show: colours dropped, a line rewritten after a carriage return
    shows its last version, trailing spaces and blank lines at either end dropped, progress
    lines (their timing is the machine's) dropped."""
    out = [_ANSI.sub("", ln).split("\r")[-1].rstrip() for ln in lines]
    out = [ln for ln in out if not _PROGRESS.match(ln)]
    while out and not out[-1]:
        out.pop()
    while out and not out[0]:
        out.pop(0)
    return out


def matches(shown: list[str], actual: list[str]) -> bool:
    shown, actual = _clean(shown), _clean(actual)
    return len(shown) == len(actual) and all(
        _line_pattern(s).fullmatch(a) for s, a in zip(shown, actual, strict=True))


def _shape(line: str) -> str:
    return _NUM.sub("#", line.replace("~", ""))


def refreshed(shown: list[str], actual: list[str]) -> list[str]:
    """The new shown output: what was printed, with the ``~`` marks of the old one kept on
    the lines that still correspond (same text apart from numbers) and the same numbers."""
    shown, actual = _clean(shown), _clean(actual)
    if matches(shown, actual):
        return shown
    new = list(actual)
    sm = difflib.SequenceMatcher(None, [_shape(s) for s in shown], [_shape(a) for a in actual],
                                 autojunk=False)
    for tag, i1, i2, j1, j2 in sm.get_opcodes():
        if tag == "equal" or (tag == "replace" and i2 - i1 == j2 - j1):
            for i, j in zip(range(i1, i2), range(j1, j2), strict=True):
                new[j] = _transfer_marks(shown[i], actual[j])
    return new


def _transfer_marks(old: str, line: str) -> str:
    marked, n = set(), 0
    for m in re.finditer(r"~?" + NUM, old):
        if m.group().startswith("~"):
            marked.add(n)
        n += 1
    if not marked:
        return line
    out, pos = [], 0
    for k, m in enumerate(_NUM.finditer(line)):
        out.append(line[pos:m.start()])
        out.append(("~" if k in marked and not line[:m.start()].endswith("~") else "")
                   + m.group())
        pos = m.end()
    out.append(line[pos:])
    return "".join(out)


def diff(shown: list[str], actual: list[str]) -> str:
    return "\n".join(difflib.unified_diff(_clean(shown), _clean(actual), "shown in the doc",
                                          "printed now", lineterm=""))


# ---------------------------------------------------------------------------------- running

def _entry_points() -> dict[str, str]:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return dict(data.get("project", {}).get("scripts", {}))


def _resolve(spec: str):
    import importlib
    mod, _, attr = spec.partition(":")
    return getattr(importlib.import_module(mod), attr)


#: the one command substitution run in this process: the folder of the shipped DFKI files
_DATA = "$(python -m dipc.data)"


def _data_folder() -> str | None:
    """What ``$(python -m dipc.data)`` gives in bash: the module's output without its trailing
    newlines (None if it fails: bash then runs the line and shows how)."""
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            runpy.run_module("dipc.data", run_name="__main__")
    except (Exception, SystemExit):  # noqa: BLE001 - bash shows the failure as it is
        return None
    return buf.getvalue().rstrip("\n")


def _expand_data(line: str) -> str | None:
    """``line`` with each ``$(python -m dipc.data)`` that bash would expand (outside single
    quotes) replaced by the folder, quoted so that the line's words are what bash's would be;
    None where that cannot be written so (unquoted, the folder has blanks or glob characters:
    bash would split or glob it)."""
    if _DATA not in line:
        return line
    folder = _data_folder()
    out, i, quote = [], 0, None
    while i < len(line):
        c = line[i]
        if quote != "'" and line.startswith(_DATA, i):
            if folder is None or (quote is None and set(folder) & set(" \t\n*?[")):
                return None
            out.append(shlex.quote(folder) if quote is None
                       else re.sub(r'(["\\])', r"\\\1", folder))
            i += len(_DATA)
            continue
        if c == "\\" and quote != "'":
            out.append(line[i:i + 2])
            i += 2
            continue
        if c in "'\"" and quote in (None, c):
            quote = None if quote else c
        out.append(c)
        i += 1
    return "".join(out)


class Runner:
    """A fresh folder for one document, and the namespace of its python blocks."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        for name in COPIED:
            if (ROOT / name).is_dir():
                shutil.copytree(ROOT / name, self.folder / name, ignore=COPY_IGNORE)
        self.before = set(self._files())
        # a module of its own, as a script's __main__ is (dataclasses and pickling look a
        # class's module up in sys.modules)
        module = types.ModuleType("__docs__")
        sys.modules["__docs__"] = module
        self.namespace: dict = module.__dict__
        self.scripts = _entry_points()
        self._bin = self.folder.parent / "bin"
        self._bin.mkdir(exist_ok=True)
        import dipc
        src = str(Path(dipc.__file__).resolve().parent.parent)
        self.env = dict(os.environ)
        self.env["PYTHONPATH"] = os.pathsep.join(
            [src] + [p for p in self.env.get("PYTHONPATH", "").split(os.pathsep) if p])
        self.env["PATH"] = str(self._bin) + os.pathsep + self.env.get("PATH", "")
        self.env.pop("DIPC_DEBUG", None)
        shims = {"python": None, "python3": None, **self.scripts}
        for name, spec in shims.items():
            p = self._bin / name
            if spec is None:
                p.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
            else:
                mod, _, attr = spec.partition(":")
                p.write_text(f"#!{sys.executable}\nimport sys\nfrom {mod} import {attr}\n"
                             f"sys.argv[0] = {name!r}\nsys.exit({attr}())\n")
            p.chmod(p.stat().st_mode | stat.S_IXUSR)

    def _files(self):
        for p in self.folder.rglob("*"):
            if p.is_file():
                yield p.relative_to(self.folder).as_posix()

    def created(self) -> list[str]:
        """Files the document's commands wrote (relative to the folder)."""
        return sorted(set(self._files()) - self.before)

    # -- one step
    def run(self, step: Step) -> None:
        if step.kind == "python":
            # from a real file (outside the folder), as a user's script or notebook cell would
            # be: tracebacks show the code, and numba can cache what the block compiles
            src = self._bin.parent / "blocks" / f"block_line{step.line}.py"
            src.parent.mkdir(exist_ok=True)
            src.write_text(step.code, encoding="utf-8")
            step.rc, out = self._in_process(lambda: exec(compile(step.code, str(src), "exec"),
                                                         self.namespace))
        else:
            step.rc, out = self._command(step.code)
        step.actual = _clean(out.splitlines())

    def _command(self, line: str) -> tuple[int, str]:
        res = self._in_process_command(_expand_data(line))
        if res is not None:
            return res
        res = subprocess.run(["bash", "-c", line], cwd=self.folder, env=self.env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=1800)
        return res.returncode, res.stdout

    def _in_process_command(self, line: str | None) -> tuple[int, str] | None:
        """Run ``line`` here if it is a plain ``dipc …`` or ``python SCRIPT.py …`` (no shell
        syntax but a final ``> FILE``); None when it needs bash."""
        if line is None:
            return None
        lex = shlex.shlex(line, posix=True, punctuation_chars=True)
        lex.whitespace_split, lex.commenters = True, "#"
        try:
            tokens = list(lex)
        except ValueError:
            tokens = []
        ops = [t for t in tokens if set(t) <= _SHELL_OPS]
        redirect = None
        if ops == [">"] and len(tokens) >= 3 and tokens[-2] == ">":
            redirect, tokens = tokens[-1], tokens[:-2]
            ops = []
        expands = any(c in t for t in tokens for c in "$`*?") or any(
            t.startswith("~") for t in tokens)
        if tokens and not ops and not expands:
            if tokens[0] in self.scripts:
                fn = _resolve(self.scripts[tokens[0]])
                return self._in_process(lambda: fn(tokens[1:]), argv=tokens, stdout_to=redirect)
            if (tokens[0] in ("python", "python3") and len(tokens) > 1
                    and tokens[1].endswith(".py")):
                script = str(self.folder / tokens[1])
                return self._in_process(lambda: runpy.run_path(script, run_name="__main__"),
                                        argv=tokens[1:], stdout_to=redirect,
                                        path0=str(Path(script).parent))
        return None

    def _in_process(self, fn, argv=None, stdout_to=None, path0=None) -> tuple[int, str]:
        """Run ``fn`` here as a fresh process would run it: in the folder, with its argv, its
        stdout and stderr captured, Python's default warning filters (each warning shown, as
        in a new process) and the signal handlers restored afterwards."""
        buf = io.StringIO()
        old = os.getcwd(), list(sys.argv), list(sys.path)
        handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        rc = 0
        with contextlib.ExitStack() as stack:
            out = buf
            if stdout_to:
                out = stack.enter_context(open(self.folder / stdout_to, "w", encoding="utf-8"))
            stack.enter_context(contextlib.redirect_stdout(out))
            stack.enter_context(contextlib.redirect_stderr(buf))
            stack.enter_context(warnings.catch_warnings())
            warnings.resetwarnings()
            warnings.simplefilter("default")        # a new interpreter's filters
            for category in (ImportWarning, PendingDeprecationWarning, DeprecationWarning,
                             ResourceWarning):
                warnings.simplefilter("ignore", category)
            warnings.showwarning = lambda message, category, filename, lineno, file=None, \
                line=None: sys.stderr.write(warnings.formatwarning(message, category, filename,
                                                                   lineno, line))
            try:
                os.chdir(self.folder)
                if argv is not None:
                    sys.argv = list(argv)
                if path0:
                    sys.path.insert(0, path0)
                fn()
            except SystemExit as exc:
                code = exc.code
                if isinstance(code, str):
                    print(code, file=sys.stderr)
                    rc = 1
                else:
                    rc = int(code or 0)
            except BaseException:  # noqa: BLE001 - shown to whoever reads the test failure
                traceback.print_exc(file=buf)
                rc = 1
            finally:
                os.chdir(old[0])
                sys.argv[:] = old[1]
                sys.path[:] = old[2]
                for sig, handler in handlers.items():
                    if handler is not None:
                        signal.signal(sig, handler)
        return rc, buf.getvalue()


@dataclass
class Problem:
    block: Block
    step: Step | None
    message: str

    def __str__(self) -> str:
        where = f"{rel(self.block.doc)}:{self.step.line}" if self.step else self.block.where()
        return f"{where}: {self.message}"


def should_run(block: Block, slow: bool) -> bool:
    if block.installs:
        return False
    if block.mark == "needs":
        import importlib.util

        return importlib.util.find_spec(block.reason) is not None
    return slow or block.mark is None


def run_document(doc: Path, folder: Path, slow: bool | None = None,
                 log=None) -> tuple[list[Block], list[Problem], Runner]:
    """Run every block of ``doc`` that this mode runs, in order, in ``folder``; record each
    step's output on it and return the problems found (stale outputs, failing commands)."""
    slow = slow_enabled() if slow is None else slow
    blocks = parse(doc)
    runner = Runner(folder)
    problems: list[Problem] = []
    for block in blocks:
        if not should_run(block, slow):
            continue
        failed = None
        for step in block.steps:
            if log:
                log(f"{rel(doc)}:{step.line}: {(step.code.splitlines() or [''])[0][:90]}")
            runner.run(step)
            error_shown = step.shown is not None and any("error" in s.lower() for s in step.shown)
            if step.rc != 0 and not error_shown:
                failed = Problem(block, step, f"exit status {step.rc}:\n" + "\n".join(step.actual))
                break
            if step.shown is not None and not matches(step.shown, step.actual):
                failed = Problem(block, step, "the shown output differs from what is printed "
                                 f"(run {REFRESH}):\n" + diff(step.shown, step.actual))
                if block.mark != "xfail":
                    problems.append(failed)
                    failed = None
        if block.mark == "xfail":
            if failed is None:
                problems.append(Problem(block, None, "marked xfail but runs as written now: "
                                        "remove its <!-- docs-test: xfail --> mark"))
        elif failed is not None:
            problems.append(failed)
            break           # the blocks after it may depend on it
    return blocks, problems, runner


def not_ignored(paths: list[str]) -> list[str]:
    """Those of ``paths`` (relative to the project root) that git would not ignore."""
    if not paths or shutil.which("git") is None:
        return []
    res = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", "--stdin"],
                         input="\n".join(paths) + "\n", text=True, capture_output=True)
    if res.returncode not in (0, 1):
        return []
    ignored = set(res.stdout.splitlines())
    return [p for p in paths if p not in ignored]


def tmp_folder(prefix: str) -> Path:
    return Path(tempfile.mkdtemp(prefix=prefix)) / "clone"
