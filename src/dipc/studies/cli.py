"""``dipc study STUDY.toml``: run, resume or inspect a study from the command line.

Two faces of the same command:

* :data:`study` — a click command the ``dipc`` group registers (``main.add_command(study)``);
  it raises :class:`dipc.DipcError` for bad input, which the ``dipc`` command turns into one
  line and exit status 2.
* :func:`study_command` — ``study_command(argv) -> exit status`` for use without the group
  (tests, scripts): bad input prints ``error: …`` and returns 2, Ctrl-C returns 130; never a
  traceback.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import click

from .. import _outdir
from .._click import refuse_empty_values
from ..errors import ConfigError, DipcError
from . import executors  # executors.make_executor looked up per run: the seam tests replace
from .builtin import BUILTIN, DESCRIPTIONS
from .engine import run_study
from .runner import validate_plan
from .sampling import build_plan, check_size
from .spec import load_study
from .store import read_json, read_table
from .summary import write_report, write_roa_report


def _saved_runs(out: Path) -> int:
    try:
        import pyarrow.parquet as pq
    except ModuleNotFoundError:  # pragma: no cover
        return 0
    n = 0
    for p in (out / "parts").glob("*.parquet"):
        with contextlib.suppress(Exception):   # a damaged part counts nothing
            n += pq.ParquetFile(p).metadata.num_rows
    return n


@click.command("study", context_settings={"help_option_names": ["-h", "--help"]},
               short_help="Many seeded runs: sweeps, region of attraction, robustness.")
@click.argument("study_file", metavar="STUDY", required=False)
@click.option("--out", "-o", type=click.Path(file_okay=False), default=None,
              help="Output folder [default: results/<study name>].")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run the chunks on this Dask scheduler instead of local processes.")
@click.option("--scheduler-file", default=None, type=click.Path(dir_okay=False),
              help="Dask scheduler file (instead of --scheduler).")
@click.option("--connect-timeout", type=float, default=20.0, show_default=True,
              help="Seconds to wait for the Dask scheduler and for its first worker.")
@click.option("--workers", "-j", type=int, default=None,
              help="Local worker processes [default: one per core].")
@click.option("--threads", type=int, default=None,
              help="numba threads per chunk [default: 1].")
@click.option("--force", is_flag=True,
              help="Discard the results a study wrote in the output folder (never a file no "
                   "study wrote: such a file under a name the study writes is refused).")
@click.option("--allow-other-version", is_flag=True,
              help="Reuse finished results that another dipc version computed (refused "
                   "otherwise); the table then lists every version.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar and no final line.")
@click.option("--no-report", is_flag=True, help="Skip report.md and the figures.")
@click.option("--report-only", is_flag=True,
              help="Only remake report.md and the figures from finished results.")
@click.option("--check", is_flag=True, help="Validate the study file, print its size, run nothing.")
@click.option("--print", "print_text", is_flag=True,
              help="Print the study file's text (e.g. of builtin:NAME) and exit.")
@click.option("--list", "list_builtin", is_flag=True, help="List the built-in studies.")
def study(study_file, out, report_only, check, print_text, list_builtin, **options):
    """Run a study: many seeded runs of the swing-up, resumable, local or on a Dask cluster.

    STUDY is a study file (TOML) or builtin:NAME (see --list). Results go to one Parquet table
    (OUT/results.parquet, a row per run) written as the study goes; an interrupted study started
    again with the same file and folder resumes where it stopped. See docs/studies.md.

    \b
    Examples:
      dipc study builtin:smoke                        # 40 runs of 6 s, a few seconds
      dipc study --list                               # the built-in studies
      dipc study builtin:gains --print > gains.toml   # start your own from a built-in one
      dipc study gains.toml --check                   # validate, print the size, run nothing
      dipc study gains.toml --out results/gains -j 4  # 4 local worker processes
      dipc study gains.toml --scheduler tcp://HOST:8786   # on a Dask cluster
      dipc study gains.toml --report-only             # remake report.md and the figures
    """
    run = SimpleNamespace(**options)   # how it runs (--scheduler … --no-report) as one argument
    if list_builtin:
        click.echo("\n".join(f"builtin:{n:<12} {DESCRIPTIONS.get(n, '')}" for n in BUILTIN))
        return 0
    if not study_file:
        raise ConfigError("STUDY: missing; must be a study file (.toml) or builtin:NAME "
                          f"({', '.join(BUILTIN)})")
    spec = load_study(study_file)
    if print_text:
        click.echo(spec.text, nl=False)
        return 0
    outp = _outdir.as_path(out, "--out") if out is not None else Path("results") / spec.name
    if check:
        click.echo(_size_line(spec))
        return 0
    if report_only:   # report.md and the figures again from the finished results
        with _outdir.folder_lock(outp, field="--out"):
            table = read_table(outp)
            if spec.kind == "roa":
                write_roa_report(outp, spec, table, read_json(outp / "roa.json"))
            else:
                write_report(outp, spec, table)
        if not run.quiet:
            click.echo(f"report: {outp / 'report.md'}")
        return 0
    return _run(spec, outp, run)


def _size_line(spec) -> str:
    """``--check``: the study file validated (its plan too), its size in one line."""
    check_size(spec)
    if spec.kind == "roa":
        return (f"study {spec.name}: region of attraction, {len(spec.roa.variants)} "
                f"variant(s), {spec.roa.samples_on + spec.roa.samples_inside} states per "
                f"level; hash {spec.short_hash}")
    plan = build_plan(spec)
    validate_plan(spec, plan)
    per = ", ".join(f"{k}: {int((plan.columns['sweep'] == k).sum())}" for k in plan.varied)
    return (f"study {spec.name}: {plan.n} runs in {plan.n_chunks} chunks of "
            f"{plan.chunk_size} ({per}); {spec.duration:g} s each; hash {spec.short_hash}")


def _run(spec, outp: Path, run: SimpleNamespace) -> int:
    """Run (or resume) the study into ``outp``; Ctrl-C and SIGTERM keep the finished runs."""
    _outdir.check_folder(outp, "--out")   # before any worker starts: a file, no rights, a
    _outdir.ensure_not_locked(outp, "--out")   # writer holding it, a lock that is a link
    t0 = time.perf_counter()
    try:   # the executor closed (on the way out of hold) after SIGTERM's handler is restored
        with contextlib.ExitStack() as hold, _sigterm_as_interrupt():
            ex = executors.make_executor(run.scheduler, run.scheduler_file, run.workers,
                                         run.threads, timeout=run.connect_timeout,
                                         quiet=run.quiet)
            hold.callback(ex_close, ex)
            where = ex.describe()
            res = run_study(spec, outp, executor=ex, force=run.force, quiet=run.quiet,
                            report=not run.no_report,
                            allow_other_version=run.allow_other_version)
    except KeyboardInterrupt as exc:
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        click.echo(f"{how}: {_saved_runs(outp)} finished runs are saved in {outp}; run the same "
                   "command again to resume", err=True)
        click.get_current_context().exit(143 if isinstance(exc, Terminated) else 130)
    if not run.quiet:
        click.echo(_done_line(spec, outp, res, time.perf_counter() - t0, where, run.no_report))
    return 0


def _done_line(spec, outp: Path, res, dt: float, where: str, no_report: bool) -> str:
    if spec.kind == "roa":
        levels = res.summary.get("roa", {})
        txt = "; ".join(f"{k}: c = {v['confirmed_level']:.4g}" for k, v in levels.items())
        return (f"study {spec.name}: {txt}; {res.computed} runs in {dt:.1f} s "
                f"({where}); results {outp / 'results.parquet'}")
    return (f"study {spec.name}: {res.n_runs} runs ({res.computed} computed, "
            f"{res.n_runs - res.computed} reused) in {dt:.1f} s ({where}); success "
            f"{100 * res.success_rate:.1f} %; results {outp / 'results.parquet'}"
            + ("" if no_report else f"; report {outp / 'report.md'}"))


refuse_empty_values(study)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C: the workers are stopped and the finished runs kept."""


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Turn SIGTERM into :class:`Terminated` while a study runs (main thread only)."""
    def handler(signum, frame):
        raise Terminated()

    main = threading.current_thread() is threading.main_thread()   # (signal's own rule)
    old = signal.signal(signal.SIGTERM, handler) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGTERM, old)


def ex_close(ex) -> None:
    with contextlib.suppress(Exception):
        ex.close()


def study_command(argv=None) -> int:
    """Run ``dipc study`` with ``argv`` (list of strings); returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        rv = study.main(args=argv, prog_name="dipc study", standalone_mode=False)
        return int(rv or 0) if isinstance(rv, int) else 0
    except DipcError as exc:
        click.echo(f"error: {exc}", err=True)
        return 2
    except click.ClickException as exc:   # (click returns an Exit's status: ctx.exit(143))
        exc.show()
        return exc.exit_code
    except (KeyboardInterrupt, click.exceptions.Abort):   # click makes a Ctrl-C an Abort
        return 130
    except OSError as exc:
        click.echo(f"error: {exc}", err=True)
        return 1
    except Exception as exc:  # a bug: still one line, with what to report
        click.echo(f"error: unexpected {type(exc).__name__}: {exc} (please report this)", err=True)
        return 1


def main() -> None:  # ``python -m dipc.studies``
    sys.exit(study_command())
