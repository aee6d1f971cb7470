"""The paper's supervisor without the laws of a joint 2 with friction (issue 20's first-call
compile).

A configuration that leaves the coast loss (``friction_joint2``), the locked catch
(``lock_angle``) and the drive's kick (``drive_kick``) off runs on ``_core.py`` rendered with
``FRICTION_LAWS = False``, which numba compiles without those laws. The truth here is the full
supervisor (``_core.supervisor``, every law compiled in): the pruned one must give its run
sample for sample, and every setting that turns a law on must get the full one.
"""

from __future__ import annotations

import numpy as np
import pytest

import dipc
from dipc.controllers.albahkali import _compiled
from dipc.controllers.albahkali import _core as cc
from dipc.sim import runs

P = dipc.PAPER


def _kernels(**settings):
    return dipc.SwingUpController(P, dipc.SwingUpConfig(**settings)).compiled()


def test_the_pruned_module_is_core_rendered_without_the_laws():
    mod = _compiled.pruned_core()
    assert mod.FRICTION_LAWS is False and cc.FRICTION_LAWS is True
    k = _kernels()
    assert k.step is mod.supervisor and k.full is cc.supervisor


@pytest.mark.parametrize("settings", [
    {"friction_joint2": (0.05, 0.0)},                       # the coast loss, Coulomb
    {"friction_joint2": (0.0, 0.002)},                      # ... viscous
    {"friction_joint2": (0.05, 0.0), "lock_angle": 0.3},    # the locked catch
    {"lock_angle": 0.3},                                    # (asks for it: the full one)
    {"friction_joint2": (0.05, 0.0), "drive_kick": 2.0},    # the drive's kick
    {"drive_kick": 2.0},
])
def test_a_setting_that_turns_a_law_on_selects_the_full_supervisor(settings):
    assert _kernels(**settings).step is cc.supervisor


@pytest.mark.parametrize("settings", [
    {}, {"friction_cart": (0.5, 0.1), "friction_joint1": (0.01, 0.0)}, {"u2_max": 5.0},
    {"approach_brake": True}, {"lock_rate": 2.0, "lock_align": 0.1},   # no lock_angle: no lock
])
def test_settings_without_a_law_of_joint_2_select_the_pruned_one(settings):
    assert _kernels(**settings).step is _compiled.pruned_core().supervisor


def test_a_batch_whose_rows_differ_in_a_law_runs_the_full_supervisor():
    x0 = np.tile(np.array(dipc.PAPER_START), (2, 1))
    kw = dict(plant="dipc", controller="albahkali")
    mixed = runs.prepare_many(x0, 1.0, friction_joint2=[(0.0, 0.0), (0.05, 0.0)], **kw)
    assert mixed["kernels"].step is cc.supervisor
    kicked = runs.prepare_many(x0, 1.0, drive_kick=[0.0, 2.0], **kw)
    assert kicked["kernels"].step is cc.supervisor
    plain = runs.prepare_many(x0, 1.0, **kw)
    assert plain["kernels"].step is _compiled.pruned_core().supervisor


def test_the_pruned_supervisor_runs_the_papers_swing_up_as_the_full_one(monkeypatch):
    """The paper's 8 s swing-up (approach, pump, brake, coast, catch, balance) on the pruned
    supervisor and on the full one: the same modes and states, bit for bit."""
    def run():
        ctrl = dipc.SwingUpController(P)
        return ctrl.compiled().step, dipc.simulate(P, ctrl, dipc.PAPER_START, 8.0)

    pruned_step, pruned = run()
    monkeypatch.setattr(_compiled, "step_for", lambda cfg: _compiled.step)
    full_step, full = run()
    assert pruned_step is not full_step and full_step is cc.supervisor
    assert len(set(pruned.modes)) >= 5 and pruned.modes[-1] == cc.BALANCE
    np.testing.assert_array_equal(pruned.modes, full.modes)
    np.testing.assert_array_equal(pruned.states, full.states)
    np.testing.assert_array_equal(pruned.inputs, full.inputs)


def test_a_switch_with_the_papers_swing_passes_the_full_step_on():
    """A Switch whose swing-up is the paper's supervisor: the switch of the pruned swing, and
    beside it the switch of the full one, which a swing with joint 2's friction runs."""
    from dipc.core.controller import common_kernels
    from dipc.core.registry import controller, plant

    pl = plant("dipc")
    plain = controller("switch", pl, swing="albahkali", catch="lqr").compiled()
    rubbed = controller("switch", pl, swing="albahkali", catch="lqr",
                        swing_settings={"friction_joint2": (0.05, 0.0)}).compiled()
    assert plain.step is not rubbed.step and plain.full is rubbed.step
    assert common_kernels([plain, rubbed]).step is rubbed.step
