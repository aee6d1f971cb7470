"""DFKI's files read as dipc's: a ``model_parameters.yml`` as double_pendulum parameters.

The DFKI RIC Underactuated Lab's ``double_pendulum`` repository (GitHub
``dfki-ric-underactuated-lab/double_pendulum``, BSD 3-Clause) stores each identified model as a
flat YAML file of ``key: number`` lines (``I1 I2 Ir b1 b2 cf1 cf2 g gr l1 l2 m1 m2 r1 r2 tl1
tl2``). Their conventions, and how they map onto dipc's (docs/plants.md, "DFKI's models"):

* angles: their q1 = 0 hanging, counter-clockwise; dipc's θ1 from the horizontal, so
  θ1 = q1 − π/2; q2 = θ2 (relative to link 1); rates and torques are the same numbers;
* ``r1``, ``r2`` are the centre-of-mass distances from each link's joint: dipc's d1, d2;
* ``I1``, ``I2`` are about each link's own joint; dipc's are about the centre of mass:
  I = I_joint − m·r² (parallel axes);
* ``Ir`` (one rotor inertia) and ``gr`` (one gear ratio) are dipc's Ir1 = Ir2 and gr1 = gr2;
  ``b1 b2`` the viscous and ``cf1 cf2`` the Coulomb coefficients of the joint friction
  b·q̇ + cf·atan(100·q̇) (kf = 100, their constant);
* ``tl1``, ``tl2`` are torque limits, not dynamics: a zero one means that joint is passive
  (tl2 = 0: the pendubot, tl1 = 0: the acrobot), which :func:`read_model` reports as
  ``variant``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .logs import _number

#: the keys of DFKI's model_parameters.yml, every one required
MODEL_KEYS = ("I1", "I2", "Ir", "b1", "b2", "cf1", "cf2", "g", "gr", "l1", "l2", "m1", "m2",
              "r1", "r2", "tl1", "tl2")
#: the steepness of DFKI's atan friction [s/rad] (a constant in their plant.py)
DFKI_KF = 100.0


@dataclass(frozen=True)
class DfkiModel:
    """A DFKI model file read: ``params`` the double_pendulum's fields (dipc's conventions),
    ``torque_limit`` (tl1, tl2) [N·m], ``variant`` the plant its torque limits make
    (double_pendulum, pendubot or acrobot), ``raw`` the file's own numbers."""

    params: dict
    torque_limit: tuple
    variant: str
    raw: dict
    source: str


def read_flat_yaml(path, keys: tuple[str, ...] = MODEL_KEYS) -> dict[str, float]:
    """A flat YAML file of ``key: number`` lines (comments and blank lines allowed), strictly:
    each of ``keys`` exactly once, nothing else; one-line errors name the line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"--params = {str(p)!r}: must be a readable model_parameters.yml "
                          f"({exc})") from None
    out: dict[str, float] = {}
    for n, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        key, sep, raw = (s.strip() for s in body.partition(":"))
        where = f"{p.name} line {n}"
        if not sep or key not in keys:
            raise ConfigError(f"{where}: {body!r}: must be 'key: number' with a key of "
                              f"{', '.join(keys)}")
        if key in out:
            raise ConfigError(f"{where}: {key} given twice")
        v = _number(raw)   # NaN for text that is not a number
        if not math.isfinite(v):
            raise ConfigError(f"{where}: {key} = {raw!r}: must be a finite number")
        out[key] = v
    missing = [k for k in keys if k not in out]
    if missing:
        raise ConfigError(f"{p.name}: {missing[0]} missing (a DFKI model_parameters.yml has "
                          f"{', '.join(keys)})")
    return out


def model_to_params(raw: dict) -> dict[str, float]:
    """DFKI's model numbers → the double_pendulum's parameter fields (module docstring)."""
    out = {f"{k}{i}": raw[f"{k}{i}"] for k in ("m", "l") for i in (1, 2)}
    out |= {f"d{i}": raw[f"r{i}"] for i in (1, 2)}
    out |= {f"I{i}": raw[f"I{i}"] - raw[f"m{i}"] * raw[f"r{i}"] ** 2 for i in (1, 2)}
    out["g"] = raw["g"]
    out |= {f"Ir{i}": raw["Ir"] for i in (1, 2)} | {f"gr{i}": raw["gr"] for i in (1, 2)}
    out |= {f"{k}{i}": raw[f"{k}{i}"] for k in ("b", "cf") for i in (1, 2)}
    out["kf"] = DFKI_KF
    return out


def params_to_model(params: dict, torque_limit=(10.0, 10.0)) -> dict[str, float]:
    """The double_pendulum's fields → DFKI's model numbers (the inverse of
    :func:`model_to_params`; ``torque_limit`` their tl1, tl2). Their file has one rotor: the
    two rotor inertias and gear ratios must be equal, and kf must be their 100."""
    for k in ("Ir", "gr"):
        if params[f"{k}1"] != params[f"{k}2"]:
            raise ConfigError(f"{k}1 = {params[f'{k}1']!r}, {k}2 = {params[f'{k}2']!r}: must "
                              f"be equal for DFKI's model_parameters.yml (one {k})")
    if params["kf"] != DFKI_KF:
        raise ConfigError(f"kf = {params['kf']!r}: must be {DFKI_KF:g} for DFKI's "
                          f"model_parameters.yml (their constant)")
    raw = {f"I{i}": params[f"I{i}"] + params[f"m{i}"] * params[f"d{i}"] ** 2 for i in (1, 2)}
    raw |= {"Ir": params["Ir1"], "gr": params["gr1"], "g": params["g"]}
    raw |= {f"{k}{i}": params[f"{k}{i}"] for k in ("b", "cf", "l", "m") for i in (1, 2)}
    raw |= {f"r{i}": params[f"d{i}"] for i in (1, 2)}
    raw |= {"tl1": float(torque_limit[0]), "tl2": float(torque_limit[1])}
    return {k: raw[k] for k in MODEL_KEYS}


def read_model(path) -> DfkiModel:
    """Read a DFKI ``model_parameters.yml`` (strictly; see :func:`read_flat_yaml`)."""
    raw = read_flat_yaml(path)
    tl = (raw["tl1"], raw["tl2"])
    variant = "acrobot" if tl[0] == 0 else "pendubot" if tl[1] == 0 else "double_pendulum"
    return DfkiModel(model_to_params(raw), tl, variant, raw, str(path))


def is_model_file(path) -> bool:
    """Whether ``--params`` names a YAML file (read as DFKI's model_parameters.yml)."""
    return Path(path).suffix.lower() in (".yml", ".yaml")
