"""The built-in studies: ``dipc study builtin:NAME``, the study files ``shipped/NAME.toml`` of
this package (the same text as examples/studies/NAME.toml).

* ``roa`` — region of attraction of the LQR catch: the largest level of V = eᵀPe that
  simulation confirms, continuous and discrete design, with and without input limits.
* ``gains`` — α, k1 and k3 under the paper's peak inputs as limits: the largest α from which
  every sampled start swings up, and the best gains for it (braking at the speed peak, and
  braking at the edge of the interval as the paper does).
* ``robustness`` — each plant parameter ±50 % in 21 steps (model mismatch), measurement noise,
  delay, input limits, rail length and cart friction, from 37 sampled starts: 10 878 runs,
  one score each.
* ``smoke`` — a 40-run study of a few seconds, to try the machinery.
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
