"""The quick subset's list kept true: a test that runs a compiled loop is in tests/conftest.py
``COMPILE`` (marked ``compile``), or it fails naming the list."""

from __future__ import annotations

import pytest

import conftest
import dipc


class _Item:
    nodeid = "tests/test_x.py::test_y"

    def __init__(self, marked: bool, fixtures=(), taken=()):
        self.marked = marked   # fixtures: its parameters; taken: by request.getfixturevalue
        self._fixtureinfo = type("Info", (), {"name2fixturedefs": {f"f{i}": (fd,) for i, fd in
                                                                    enumerate(fixtures)}})()
        self._request = type("Request", (), {"_fixture_defs": {f"t{i}": fd for i, fd in
                                                               enumerate(taken)}})()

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


def test_a_test_whose_fixture_ran_a_loop_when_it_was_made_fails_too():
    made, other = object(), object()     # two fixture definitions; ``made`` ran a loop
    try:
        conftest._loop_fixtures[made] = "dipc_loop_kernels_basic_0123"
        with pytest.raises(pytest.fail.Exception, match="runs the compiled loop "
                           "dipc_loop_kernels_basic_0123 "):
            _call(_Item(marked=False, fixtures=(other, made)))
        with pytest.raises(pytest.fail.Exception, match="dipc_loop_kernels_basic_0123 "):
            _call(_Item(marked=False, fixtures=(other,), taken=(made,)))
        assert _call(_Item(marked=False, fixtures=(other,))) == "passed"
        assert _call(_Item(marked=True, fixtures=(made,))) == "passed"
    finally:
        del conftest._loop_fixtures[made]


def test_a_run_is_seen_where_it_asks_for_its_loop():
    """(In COMPILE: it runs the paper's loop.) A single run asks ``dipc.loop`` for its module
    through the watched name."""
    conftest._ran.clear()
    dipc.simulate(dipc.PAPER, dipc.SwingUpController(dipc.PAPER), dipc.PAPER_START, 0.01)
    assert [m for m in conftest._ran if m.startswith("dipc_loop_")], conftest._ran
