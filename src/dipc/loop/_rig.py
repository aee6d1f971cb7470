"""The rig's stages of a plant (``_rig_template.py``), rendered and imported once per plant."""

from __future__ import annotations

from pathlib import Path

from .._render import load_rendered, render, where

_TEMPLATE = Path(__file__).with_name("_rig_template.py")


def rig_stages(rk4_step, rk4_step_friction, state_tuple, input_tuple):
    """(rig_measure, rig_actuate) of the plant whose kernels these are: a module rendered from
    ``_rig_template.py`` with them bound, shared by every loop on that plant."""
    kernels = {"rk4_step": rk4_step, "rk4_step_friction": rk4_step_friction,
               "state_tuple": state_tuple, "input_tuple": input_tuple}
    found = {alias: where(fn, alias) for alias, fn in kernels.items()}
    lines = [f"from {mod} import {name} as {alias}" for alias, (mod, name) in found.items()]
    tag = found["rk4_step"][0].rsplit(".", 1)[-1]
    mod = load_rendered(*render(_TEMPLATE, lines, {}, "dipc_rig_" + tag,
                                [m for m, _ in found.values()]))
    return mod.rig_measure, mod.rig_actuate
