"""The built-in studies: ``dipc study builtin:NAME``, the study files ``shipped/NAME.toml`` of
this package (the same text as examples/studies/NAME.toml); each file's opening comment says
what it studies and why, :data:`DESCRIPTIONS` says it in one line (``roa``, ``gains``,
``robustness``, and ``smoke``: a short study to try the machinery).
"""

from __future__ import annotations

from pathlib import Path

#: the folder of the built-in study files (package data)
HERE = Path(__file__).resolve().parent / "shipped"

BUILTIN: dict[str, str] = {name: (HERE / f"{name}.toml").read_text(encoding="utf-8")
                           for name in ("roa", "gains", "robustness", "smoke")}
ROA, GAINS, ROBUSTNESS, SMOKE = BUILTIN.values()

DESCRIPTIONS = {
    "roa": "region of attraction of the LQR catch (bisection on V = eᵀPe)",
    "gains": "largest alpha and best k1, k3 under input limits",
    "robustness": "±50 % plant parameters, noise, delay, limits, rail, friction: 10 878 runs",
    "smoke": "40 short runs to try the machinery",
}
