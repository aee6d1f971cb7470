"""A linear-quadratic regulator for any plant of the registry, about any equilibrium.

``u = u* − K·(s − s*)`` with angle errors wrapped to (−π, π]; K from the plant's linearization
(:meth:`dipc.core.plant.Plant.linearize`) by the continuous or the discrete (zero-order-hold)
Riccati equation, as :func:`dipc.control.lqr_design` does for the DIPC. One mode, ``balance``.
Compiled: ``prepare``/``reset``/``step_<m>`` for m = 1, 2, 3 inputs (a compiled step returns a
tuple of as many floats as the plant has inputs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .._util.scalar import FAST, wrap_angle
from ..core.controller import CompiledController
from ..core.settings import per_input, per_state, setting
from ..errors import ConfigError, field_error


def discretize_zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization by the matrix exponential of [[A, B], [0, 0]]·dt."""
    from scipy.linalg import expm  # here, and in riccati_gain: half of `import dipc`'s time

    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = a
    blk[:n, n:] = b
    e = expm(blk * dt)
    return e[:n, :n], e[:n, n:]


def riccati_gain(a, b, q, r, control_rate: float | None, n=None):
    """(K, P) of the LQR for ṡ = A·s + B·u, cost ∫ sᵀQs + uᵀRu (+ 2·sᵀNu with a cross weight
    ``n``): continuous when ``control_rate`` is None, else for the ZOH-sampled plant at that
    rate (Q, R, N per second)."""
    import scipy.linalg

    nt = 0.0 if n is None else n.T
    if control_rate is None:
        p = scipy.linalg.solve_continuous_are(a, b, q, r, s=n)
        return np.linalg.solve(r, b.T @ p + nt), p
    dt = 1.0 / float(control_rate)
    ad, bd = discretize_zoh(a, b, dt)
    p = scipy.linalg.solve_discrete_are(ad, bd, q * dt, r * dt, s=None if n is None else n * dt)
    return np.linalg.solve(r * dt + bd.T @ p @ bd, bd.T @ p @ ad + nt * dt), p


def diagonals(q, r, n: int, m: int, names=("q", "r")) -> tuple[np.ndarray, np.ndarray]:
    """The diagonals of Q (n finite numbers ≥ 0) and R (m finite numbers > 0) as float arrays,
    or one line naming the field (``names``)."""
    q, r = np.asarray(q, dtype=float), np.asarray(r, dtype=float)
    if q.shape != (n,) or not np.all(np.isfinite(q)) or np.any(q < 0):
        raise field_error(ConfigError, names[0], q.tolist(),
                          f"{n} finite numbers ≥ 0 (diagonal of Q)")
    if r.shape != (m,) or not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise field_error(ConfigError, names[1], r.tolist(),
                          f"{m} finite numbers > 0 (diagonal of R)")
    return q, r


@njit(**FAST)
def prepare(c):
    """(K (m×n), target, angle flags, u*, scratch) from the packed configuration; n and m are
    its first two entries."""
    n, m = int(c[0]), int(c[1])
    a = 2
    k = c[a:a + m * n].reshape((m, n))
    a += m * n
    target = c[a:a + n]
    angle = c[a + n:a + 2 * n]
    ueq = c[a + 2 * n:a + 2 * n + m]
    return k, target, angle, ueq, np.empty(m)


@njit(**FAST)
def reset(mem, k, target, angle, ueq, out):
    mem[0] = 0.0


@njit(**FAST)
def _law(y, k, target, angle, ueq, out):
    n = target.shape[0]
    for i in range(out.shape[0]):
        v = ueq[i]
        for j in range(n):
            e = y[j] - target[j]
            if angle[j] > 0.5:
                e = wrap_angle(e)
            v -= k[i, j] * e
        out[i] = v


@njit(**FAST)
def step_1(t, y, mem, k, target, angle, ueq, out):
    _law(y, k, target, angle, ueq, out)
    return (out[0],)


@njit(**FAST)
def step_2(t, y, mem, k, target, angle, ueq, out):
    _law(y, k, target, angle, ueq, out)
    return (out[0], out[1])


@njit(**FAST)
def step_3(t, y, mem, k, target, angle, ueq, out):
    _law(y, k, target, angle, ueq, out)
    return (out[0], out[1], out[2])


_STEPS = {1: step_1, 2: step_2, 3: step_3}


@dataclass(frozen=True)
class LQRSettings:
    """The settings of the registry's ``lqr`` (one weight per state entry and per input)."""

    q: tuple | None = per_state(1.0, doc="diagonal of Q (weight on each state error)")
    r: tuple | None = per_input(1.0, doc="diagonal of R (weight on each input)")
    discrete: bool = setting(True, doc="discrete design at the control rate (false: continuous)")


class LQR:
    """LQR balance of ``plant`` about ``equilibrium`` (default: its target state, u* = 0).

    ``q``/``r`` the diagonals of Q and R (default: ones); ``control_rate`` [Hz] for the discrete
    design of the sampled loop, None for the continuous one; ``params`` the model (default: the
    plant's). ``K``, ``P``: gain and cost-to-go matrix (V(e) = eᵀPe); ``gain`` a (K, P) designed
    elsewhere (the DIPC's :class:`~dipc.LQRController` passes the paper's analytic design) instead
    of the Riccati design on the plant's linearization.
    """

    mode_names = ("balance",)
    mode_code = 0

    def __init__(self, plant, params=None, q=None, r=None, equilibrium=None, u_eq=None,
                 control_rate: float | None = 1000.0, gain=None):
        self.plant = plant
        self.params = plant.params if params is None else params
        n, m = plant.n_state, plant.n_input
        if m not in _STEPS:
            raise field_error(ConfigError, "plant", plant.name, "a plant with 1 to 3 inputs for the compiled LQR")
        self.q, self.r = diagonals(np.ones(n) if q is None else q, np.ones(m) if r is None else r,
                                   n, m)
        self.equilibrium = np.array(plant.state.target if equilibrium is None else equilibrium, dtype=float)
        self.u_eq = np.zeros(m) if u_eq is None else np.asarray(u_eq, dtype=float)
        self.control_rate = control_rate
        if gain is None:    # the Riccati design on the plant's linearization
            a, b = plant.linearize(self.equilibrium, self.u_eq, self.params)
            try:
                gain = riccati_gain(a, b, np.diag(self.q), np.diag(self.r), control_rate)
            except (np.linalg.LinAlgError, ValueError) as exc:
                raise field_error(ConfigError, "params", plant.name, "a plant whose linearization "
                                  f"has a stabilizing LQR ({exc})") from None
        self.K, self.P = gain
        self.memory = np.zeros(1)

    def reset(self) -> None:
        self.memory[0] = 0.0

    def __call__(self, t, measured):
        e = np.asarray(measured, dtype=float) - self.equilibrium
        ang = np.asarray(self.plant.state.angles)
        e[ang] = (e[ang] + math.pi) % (2 * math.pi) - math.pi
        return tuple(self.u_eq - self.K @ e)

    def cost_to_go(self, state) -> float:
        e = np.asarray(state, dtype=float) - self.equilibrium
        ang = np.asarray(self.plant.state.angles)
        e[ang] = (e[ang] + math.pi) % (2 * math.pi) - math.pi
        return float(e @ self.P @ e)

    def settings(self) -> dict:
        return {"type": "lqr", "plant": self.plant.name, "lqr_q": self.q.tolist(),
                "lqr_r": self.r.tolist(), "control_rate": self.control_rate,
                "equilibrium": self.equilibrium.tolist(), "K": self.K.tolist()}

    def config_array(self) -> np.ndarray:
        """The compiled step's configuration: n, m, K row by row, the equilibrium, the angle
        flags, the equilibrium input (a 0.2 name)."""
        n, m = self.plant.n_state, self.plant.n_input
        ang = np.array(self.plant.state.angles, dtype=float)
        return np.concatenate([[n, m], self.K.ravel(), self.equilibrium, ang, self.u_eq])

    def compiled(self) -> CompiledController:
        return CompiledController(prepare, reset, _STEPS[self.plant.n_input], self.config_array(),
                                  self.memory, catch_mode=0)
