"""The quick subset's list kept true: a test that runs a compiled loop is in tests/conftest.py
``COMPILE`` (marked ``compile``), or it fails naming the list."""

from __future__ import annotations

import pytest

import conftest
import dipc


class _Item:
    nodeid = "tests/test_x.py::test_y"

    def __init__(self, marked: bool):
        self.marked = marked

    def get_closest_marker(self, name):
        return object() if self.marked and name == "compile" else None


def _call(item):
    """Drive conftest's ``pytest_runtest_call`` wrapper around a test body that returned."""
    gen = conftest.pytest_runtest_call(item)
    next(gen)
    try:
        gen.send(None)
    except StopIteration:
        return "passed"


def test_a_test_outside_the_list_that_ran_a_loop_fails_naming_the_list():
    try:
        conftest._ran[:] = ["dipc_loop_pendubot_lqr_0123"]
        with pytest.raises(pytest.fail.Exception, match=r"^tests/conftest.py COMPILE: "
                           r"tests/test_x.py::test_y runs the compiled loop "
                           r"dipc_loop_pendubot_lqr_0123 .*: add the test to COMPILE$"):
            _call(_Item(marked=False))
        assert _call(_Item(marked=True)) == "passed"
        conftest._ran.clear()
        assert _call(_Item(marked=False)) == "passed"
    finally:
        conftest._ran.clear()    # this test itself ran no loop


def test_a_run_is_seen_where_it_asks_for_its_loop():
    """(In COMPILE: it runs the paper's loop.) A single run and a batch ask ``dipc.loop`` for
    their module through the watched name."""
    conftest._ran.clear()
    dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.01)
    assert [m for m in conftest._ran if m.startswith("dipc_loop_")], conftest._ran
