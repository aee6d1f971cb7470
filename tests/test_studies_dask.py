"""The same study on a Dask cluster (loopback only): equal to the local executors run for run
(the study run in this process, which the local processes equal: tests/test_studies_run.py),
through the library and through ``--scheduler``; a worker killed mid-chunk has its chunk redone."""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from dipc.studies import DaskExecutor, InlineExecutor, run_study  # noqa: E402
from dipc.studies.cli import study_command  # noqa: E402
from dipc.studies.runner import run_chunk  # noqa: E402
from dipc.studies.store import read_table, tables_equal  # noqa: E402

STUDY = """\
[study]
name = "dask-tiny"
duration = 1.5
seed = 21
chunk_size = 6
metrics = ["success", "times", "peaks", "stop_reason"]

[[sweep]]
name = "k1"
k1 = [0.5, 1.0, 2.0]
start_th2 = { offset = [-0.2, 0.2], steps = 4 }

[[sweep]]
name = "noise"
sampling = "lhs"
n = 6
noise_level = { range = [0.0, 2.0] }
"""
N_RUNS = 12 + 6


def _cluster(**kw):
    opts = dict(n_workers=1, threads_per_worker=2, processes=False, host="127.0.0.1", protocol="tcp",
                dashboard_address=None, silence_logs=40)
    opts.update(kw)
    return distributed.LocalCluster(**opts)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask")
    p = d / "study.toml"
    p.write_text(STUDY, encoding="utf-8")
    local = run_study(p, d / "local", InlineExecutor(), report=False).table
    return p, local


def test_dask_cluster_equals_local_executor(study, tmp_path):
    path, local = study
    with _cluster() as cluster, distributed.Client(cluster) as client:
        res = run_study(path, tmp_path / "dask", DaskExecutor(client=client), report=False)
        assert res.computed == N_RUNS
        assert tables_equal(res.table, local)
        # --scheduler tcp://127.0.0.1:PORT through the command line
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        out = tmp_path / "cli"
        assert study_command([str(path), "--out", str(out), "--scheduler", addr, "--quiet",
                              "--no-report"]) == 0
        assert tables_equal(read_table(out), local)


def test_cli_success_line_names_the_cluster(study, tmp_path, capsys):
    """Not quiet: status 0 and the final line says where the runs ran (the executor is
    described although its client is closed by then)."""
    path, local = study
    with _cluster() as cluster:
        addr = cluster.scheduler_address
        assert study_command([str(path), "--out", str(tmp_path / "o"), "--scheduler", addr,
                              "--no-report"]) == 0, capsys.readouterr().err
    out, err = capsys.readouterr()
    assert f"study dask-tiny: {N_RUNS} runs ({N_RUNS} computed, 0 reused)" in out
    assert f"(dask {addr}, 1 worker(s))" in out
    assert "error" not in err


def test_scheduler_file(study, tmp_path):
    path, local = study
    sched_file = tmp_path / "scheduler.json"
    with _cluster(scheduler_kwargs={"scheduler_file": str(sched_file)}):
        assert sched_file.is_file()
        out = tmp_path / "out"
        assert study_command([str(path), "--out", str(out), "--scheduler-file", str(sched_file),
                              "--quiet", "--no-report"]) == 0
        assert tables_equal(read_table(out), local)


def test_unreachable_scheduler_is_a_config_error(study, tmp_path, capsys):
    path, _ = study
    rc = study_command([str(path), "--out", str(tmp_path / "x"), "--scheduler",
                        "tcp://127.0.0.1:9", "--connect-timeout", "1", "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "reachable Dask scheduler" in err and "Traceback" not in err


def _one_error_line(capsys, *needles):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    for n in needles:
        assert n in err[0], err
    return err[0]


@pytest.mark.parametrize("content", ["garbage\n", "{}", '{"address": 5}', "[1, 2]", ""])
def test_damaged_scheduler_file_is_one_line(study, tmp_path, capsys, content):
    path, _ = study
    f = tmp_path / "sched.json"
    f.write_text(content, encoding="utf-8")
    rc = study_command([str(path), "--out", str(tmp_path / "x"), "--scheduler-file", str(f),
                        "--connect-timeout", "1", "--quiet"])
    assert rc == 2
    _one_error_line(capsys, "scheduler_file = ", "Dask scheduler file")


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf"])
def test_connect_timeout_must_be_positive(study, tmp_path, capsys, value):
    path, _ = study
    rc = study_command([str(path), "--out", str(tmp_path / "x"), "--scheduler",
                        "tcp://127.0.0.1:9", "--connect-timeout", value])
    assert rc == 2
    _one_error_line(capsys, "connect_timeout = ", "must be a finite number of seconds > 0")


def test_scheduler_without_workers_says_so_and_gives_up(study, tmp_path, capsys):
    path, _ = study
    with _cluster(n_workers=0) as cluster:
        addr = cluster.scheduler_address
        rc = study_command([str(path), "--out", str(tmp_path / "x"), "--scheduler", addr,
                            "--connect-timeout", "1"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith(f"waiting up to 1 s for a Dask worker to join {addr}"), err
    assert len(err) == 2 and err[1].startswith("error: "), err
    assert "must have at least one worker; none joined in 1 s" in err[1]
    assert not (tmp_path / "x").exists()   # nothing was started


def _dying(marker: str, task):
    """Kill the worker process the first time it runs the chunk holding run 6."""
    if 6 in list(task["columns"]["run"]) and not os.path.exists(marker):
        Path(marker).write_text("died\n")
        os._exit(13)
    return run_chunk(task)


class _DyingDask(DaskExecutor):
    def __init__(self, marker, **kw):
        super().__init__(**kw)
        self.marker = marker

    def run(self, fn, tasks, on_result):
        return super().run(functools.partial(_dying, self.marker), tasks, on_result)


def test_killed_dask_worker_has_its_chunk_redone(study, tmp_path):
    import cloudpickle

    path, local = study
    marker = str(tmp_path / "marker")
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        with _cluster(processes=True, threads_per_worker=1) as cluster, \
                distributed.Client(cluster) as client:
            res = run_study(path, tmp_path / "out", _DyingDask(marker, client=client),
                            report=False)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert os.path.exists(marker)
    assert tables_equal(res.table, local)
