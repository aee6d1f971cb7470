"""The base parameters of a planar chain and its regressor: M(q)·q̈ + h(q, q̇) = Y(q, q̇, q̈)·β.

A chain's equations (:mod:`dipc.plants.chain`) are linear in each link's mass m_i, first moment
m_i·d_i and inertia about its joint I_i + m_i·d_i², in the cart's mass m0 and friction b0, the
rotor inertias Ir_i and the joint friction b_i, cf_i, once the lengths l_i, g, the gear ratios
gr_i and the atan's steepness kf are known (measured, kept from a prior). Not all of them can be
told apart. The combinations the dynamics can determine (the *base parameters*, regrouped from
the tip: a link's mass acts as a point mass at its joint, on the links before it) are::

    a_i = m_i·d_i + (m_{i+1} + … + m_n)·l_i                        first moment about joint i
    J_i = I_i + m_i·d_i² + (m_{i+1} + … + m_n)·l_i² [+ gr_1²·Ir_1 for i = 1]   inertia about joint i
    M   = m0 + m1 + … + mn                (a cart; on a fixed base the total mass does nothing)
    b0                                    (a cart's viscous friction)
    Ir_i, i ≥ 2                           rotor i (it rides on link i−1; rotor 1 turns with the
                                          base, so it only adds gr_1²·Ir_1 to J_1, and a rotor
                                          without gear, gr_i = 0, only Ir_i to J_{i−1})
    b_i, cf_i                             joint friction b_i·θ̇_i + cf_i·atan(kf·θ̇_i)

(for the DIPC, without drives: M, a1, a2, J1, J2, b0 — the paper's plant's base parameters).
The columns of Y are not written out by hand: each is the chain's own generated ``tau_rows``
kernel (M·q̈ + h from its ``mass_bias``) evaluated with a parameter set that has one base
parameter at 1 and the rest 0 (the equations being linear, that is the column), so the
regressor is the derivation's (tests/test_identify_chain.py checks Y·β = M·q̈ + h on random
states and parameters, and that the columns are independent).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from .chain import Chain, shipped

#: the measured quantities the regressor needs (kept from a prior, not fitted)
KEPT_KINDS = ("l", "g", "gr", "kf")


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a chain (module docstring): ``names`` in the regressor's column
    order, ``units``, ``descriptions`` (their definition), ``kinds`` ("mass", "moment",
    "inertia", "rotor", "viscous", "coulomb"); ``folded`` the rotors i ≥ 2 without gear, whose
    Ir_i is part of J_{i−1}."""

    chain: Chain
    names: tuple
    units: dict
    descriptions: dict
    kinds: dict
    folded: tuple = ()

    def values(self, params: dict) -> np.ndarray:
        """β of a full parameter set (a dict or PlantParams of the chain's fields)."""
        p = _as_dict(params)
        n = self.chain.n_links
        out = {}
        for i in range(1, n + 1):
            beyond = sum(p[f"m{k}"] for k in range(i + 1, n + 1))
            out[f"a{i}"] = p[f"m{i}"] * p[f"d{i}"] + beyond * p[f"l{i}"]
            out[f"J{i}"] = p[f"I{i}"] + p[f"m{i}"] * p[f"d{i}"] ** 2 + beyond * p[f"l{i}"] ** 2
        if self.chain.drives:
            out["J1"] += p["gr1"] ** 2 * p["Ir1"]
        for i in self.folded:
            out[f"J{i - 1}"] += p[f"Ir{i}"]
        if self.chain.has_cart:
            out["M"] = p["m0"] + sum(p[f"m{k}"] for k in range(1, n + 1))
        return np.array([out[k] if k in out else p[k] for k in self.names])   # the rest (b0, …): itself


def _as_dict(params) -> dict:
    return dict(params) if isinstance(params, dict) else params.as_dict()


def base_parameters(chain: Chain | str, kept=None) -> BaseParameters:
    """The base parameters of a chain (or a shipped chain's name); ``kept`` (the measured
    values, optional) folds a rotor whose gear ratio is 0 into the link before it."""
    ch = shipped(chain) if isinstance(chain, str) else chain
    kept = {} if kept is None else _as_dict(kept)
    folded = tuple(i for i in range(2, ch.n_links + 1)
                   if ch.drives and kept.get(f"gr{i}", 1.0) == 0.0)
    links = range(1, ch.n_links + 1)
    rotor1 = " + gr1²·Ir1" if ch.drives else ""
    # (name, unit, description, kind) in the regressor's column order
    rows = [("M", "kg", "m0 + m1 + … (total mass)", "mass")] if ch.has_cart else []
    rows += [(f"a{i}", "kg·m", f"first moment about joint {i}", "moment") for i in links]
    rows += [(f"J{i}", "kg·m²", f"inertia about joint {i}" + (rotor1 if i == 1 else ""), "inertia")
             for i in links]
    rows += [("b0", "N·s/m", "cart viscous friction", "viscous")] if ch.has_cart else []
    if ch.drives:
        rows += [(f"Ir{i}", "kg·m²", f"rotor {i} inertia", "rotor") for i in links
                 if i > 1 and i not in folded]
        rows += [(f"b{i}", "N·m·s/rad", f"joint {i} viscous friction", "viscous") for i in links]
        rows += [(f"cf{i}", "N·m", f"joint {i} Coulomb friction (atan)", "coulomb") for i in links]
    return BaseParameters(ch, tuple(r[0] for r in rows),
                          *({r[0]: r[k] for r in rows} for k in (1, 2, 3)), folded)


def unit_parameter_sets(bp: BaseParameters, kept: dict) -> list:
    """One parameter array per base parameter (rows, the chain's field order) whose dynamics
    are that parameter's column of Y: the kept lengths, g, gear ratios and kf from ``kept``,
    every mass, inertia and friction 0 but what makes that one base parameter 1 and leaves the
    others 0: a list of (array, array to subtract or None) — a first moment's column is a link
    with m·d = 1 and I + m·d² = 0 minus the point mass m = 1 at its joint."""
    fields = bp.chain.param_fields
    base = np.array([float(kept[f]) if f.rstrip("0123456789") in KEPT_KINDS else 0.0
                     for f in fields])
    idx = {f: k for k, f in enumerate(fields)}
    out = []
    for name in bp.names:
        a, b = base.copy(), None
        if name[0] == "a":
            i = name[1:]
            a[idx[f"m{i}"]], a[idx[f"d{i}"]], a[idx[f"I{i}"]] = 1.0, 1.0, -1.0
            b = base.copy()
            b[idx[f"m{i}"]] = 1.0
        else:                           # M: m0; J_i: I_i; b0, Ir_i, b_i, cf_i: the field itself
            a[idx["m0" if name == "M" else "I" + name[1:] if name[0] == "J" else name]] = 1.0
        out.append((a, b))
    return out


def regressor(bp: BaseParameters, kept: dict, q, qd, qdd) -> np.ndarray:
    """Y (n, n_q, len(bp.names)) at positions ``q``, rates ``qd``, accelerations ``qdd`` (each
    (n, n_q), the chain's coordinates); ``kept`` gives the lengths, g, gear ratios and kf
    (a dict or PlantParams with the chain's fields)."""
    ch = bp.chain
    kept = _as_dict(kept)
    q, qd, qdd = (np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(-1, ch.n_q))
                  for a in (q, qd, qdd))
    states = np.empty((len(q), 2 * ch.n_q))
    states[:, 0::2], states[:, 1::2] = q, qd
    # the plant's own generated kernel (array arguments only: numba's cache serves it)
    tau_rows = importlib.import_module(f"dipc.plants.generated.{ch.name}").tau_rows

    def rows(p):
        out = np.empty((len(q), ch.n_q))
        tau_rows(p, states, qdd, out)
        return out

    return np.stack([rows(a) if b is None else rows(a) - rows(b)
                     for a, b in unit_parameter_sets(bp, kept)], axis=-1)


__all__ = ["BaseParameters", "base_parameters", "regressor", "unit_parameter_sets"]
