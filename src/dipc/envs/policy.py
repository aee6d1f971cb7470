"""Controllers of the registry as policies on an environment's observations."""

from __future__ import annotations

import math

import numpy as np

from ..controllers.albahkali.control import SwingUpConfig, SwingUpController, max_safe_k3
from ..core.registry import controller as make_controller
from ..errors import ConfigError, field_error

#: the paper's brake gain k3 [1/s] (Sec. VI); a sampled brake needs k3 ≤ the control rate
PAPER_K3 = 1000.0


def default_controller(env, params=None):
    """The controller a :class:`ControllerPolicy` uses by default, and a sentence saying what it is.

    DIPC: the paper's supervisor (:class:`dipc.SwingUpController`, k1 = k2 = 1, α = 0.2) told the
    environment's input limits, with the brake gain k3 = min(1000, the largest safe gain at the
    control rate and sensor delay, :func:`dipc.control.max_safe_k3`): the paper's 1000 1/s
    needs 1 kHz. Pendubot, triple: the registry's LQR about the upright (a balance controller:
    their swing-up controllers do not exist yet).
    """
    s = env.settings
    model = s.model.params if params is None else params
    if s.model.name == "dipc":
        k3 = min(PAPER_K3, max_safe_k3(s.control_rate, s.delay))
        cfg = SwingUpConfig(k3=k3, u1_max=s.u_max[0], u2_max=s.u_max[1])
        return (SwingUpController(model, cfg, control_rate=s.control_rate),
                f"the paper's swing-up controller (k3 = {k3:g} 1/s at {s.control_rate:g} Hz)")
    return (make_controller("lqr", s.model, params=model, control_rate=s.control_rate),
            f"the LQR about the upright of {s.model.name} (balance only: no swing-up controller yet)")


class ControllerPolicy:
    """``action = policy(obs)``: a controller of the registry acting on an environment.

    ``controller``: ``None`` (:func:`default_controller`), a registry name (built for the
    environment's plant and control rate with ``settings``), or an object with ``reset()`` and
    ``__call__(t, state) -> inputs``. ``params``: the controller's model of the plant (default
    the plant's nominal parameters; an environment made with other ``params`` is then a model
    error).

    The policy rebuilds the state from the observation (each angle by ``atan2`` of its sine and
    cosine, unwrapped against the previous sample, as an encoder counts turns), calls the
    controller at the environment's time, and returns the inputs divided by the input limits,
    clipped to [−1, 1]. It starts the controller over when the environment was reset (it
    watches the environment's reset count), so it needs no call of its own between episodes.
    """

    def __init__(self, env, controller=None, params=None, **settings):
        base = getattr(env, "unwrapped", env)
        if not hasattr(base, "settings") or not hasattr(base, "episode"):
            raise field_error(ConfigError, "env", type(env).__name__,
                              "a single dipc environment (gymnasium.make('dipc/...'))")
        self.env = base
        s = base.settings
        if controller is None:
            if settings:
                k = sorted(settings)[0]
                raise field_error(ConfigError, k, settings[k], "a setting of a controller given by name")
            self.controller, self.description = default_controller(base, params)
        elif isinstance(controller, str):
            settings.setdefault("control_rate", s.control_rate)
            self.controller = make_controller(controller, s.model, params=params, **settings)
            self.description = f"the registry's {controller!r} controller"
        elif callable(controller) and hasattr(controller, "reset"):
            self.controller, self.description = controller, type(controller).__name__
        else:
            raise field_error(ConfigError, "controller", controller,
                              "None, a registry name or an object with reset() and __call__(t, state)")
        pl = s.model
        self._u_max = np.array(s.u_max)
        self._dt = s.dt
        self._angles = [2 * q for q in range(pl.n_state // 2) if pl.state.angles[2 * q]]
        # where each position sits in the observation (angles: their sine; the cosine next)
        widths = [2 if pl.state.angles[j] else 1 for j in range(0, pl.n_state, 2)]
        self._pos_at = [sum(widths[:q]) for q in range(len(widths))]
        self._n = pl.n_state
        self._episode = None          # (the first call resets: the step count, the controller)
        self._prev = None

    def reset(self) -> None:
        """Start the controller over (done by itself after each reset of the environment)."""
        self.controller.reset()
        self._prev = None
        self._k = 0
        self._episode = self.env.episode

    def state_of(self, obs) -> np.ndarray:
        """The state the observation shows (angles unwrapped against the previous call's)."""
        o = np.asarray(obs, dtype=float)
        s = np.empty(self._n)
        s[1::2] = o[len(o) - self._n // 2:]   # the rates: the observation's last entries
        for q, at in enumerate(self._pos_at):
            j = 2 * q
            if j in self._angles:
                th = math.atan2(o[at], o[at + 1])
                if self._prev is not None:
                    d = th - self._prev[j]
                    th = self._prev[j] + (d - 2 * math.pi * math.floor((d + math.pi) / (2 * math.pi)))
                s[j] = th
            else:
                s[j] = o[at]
        return s

    def __call__(self, obs) -> np.ndarray:
        if self._episode != self.env.episode:
            self.reset()
        s = self.state_of(obs)
        self._prev = s
        u = np.asarray(self.controller(self._k * self._dt, s), dtype=float)
        self._k += 1
        return np.clip(u / self._u_max, -1.0, 1.0)

    @property
    def mode(self) -> str:
        """The controller's mode now (``"-"`` for a controller without modes)."""
        m = getattr(self.controller, "mode", None)
        return m if isinstance(m, str) else "-"
