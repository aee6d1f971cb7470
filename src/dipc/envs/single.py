"""One environment: a plant of the registry, its RK4 under a zero-order hold, a sensor, a reward."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from ..errors import ConfigError, field_error
from ._common import Packed, checked_actions, noise_stream, observation_layout, start_state
from .kernels import step_module
from .settings import EnvSettings


class PlantEnv(gym.Env):
    """A swing-up or balance task on any plant of the registry (see docs/gym.md).

    ``gymnasium.make("dipc/DIPCSwingUp-v0", **settings)`` builds one; every keyword is a field
    of :class:`~dipc.envs.settings.EnvSettings`. One :meth:`step` holds the scaled action for
    :attr:`dt` seconds over ``substeps`` steps of the plant's RK4 (one compiled call).
    """

    metadata = {"render_modes": []}

    def __init__(self, render_mode=None, **settings):
        if render_mode is not None:
            raise field_error(ConfigError, "render_mode", render_mode,
                              "None (draw a run with dipc.plot or dipc.animate)")
        self.settings = EnvSettings.of(**settings)
        self.plant = self.settings.model
        self.dt = self.settings.dt
        self.render_mode = None
        self.obs_names, self.obs_units, high = observation_layout(self.plant)
        self.observation_space = gym.spaces.Box(-high, high, dtype=np.float64)
        m = self.plant.n_input
        self.action_space = gym.spaces.Box(-np.ones(m), np.ones(m), dtype=np.float64)
        self._mod = step_module(self.plant)
        self._x = Packed(self.settings, 1)
        # one step's arguments, made once: the action row (Packed.a) and the outputs are reused
        self._out = self._x.outputs()
        self._args = self._x.args(self._out)
        self._noise_rng = None
        self._k = -1                  # steps taken in this episode (−1: not reset yet)
        self.episode = 0              # resets so far (a policy watches it to start over)

    # ---- state -------------------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """The plant's true state now (a copy; the observation is what the sensor shows)."""
        return self._x.s[0].copy()

    @property
    def t(self) -> float:
        """Simulated time since the reset [s]."""
        return max(self._k, 0) * self.dt

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None or self._noise_rng is None:
            self._noise_rng = noise_stream(self.np_random)
        x = self._x
        x.s[0] = start_state(self.settings, self.np_random, options)
        x.hist[0] = x.s[0]
        x.k[0] = 0
        x.done[0] = True            # observe only
        self._draw_noise()
        x.a[0] = 0.0
        self._mod.step_rows(*self._args)
        self._k = 0
        self.episode += 1
        return self._out[0][0].copy(), {"success": x.flag(0)[2], "state": x.s[0].copy()}

    def step(self, action):
        if self._k < 0:
            raise field_error(ConfigError, "step", "before reset", "reset() first")
        x = self._x
        x.a[0] = checked_actions(action, (x.m,), "action")
        x.done[0] = False
        self._draw_noise()
        self._mod.step_rows(*self._args)   # (it refuses nothing the check passed)
        self._k += 1
        (obs, rew), (term, trunc, ok) = self._out, x.flag(0)
        info = {"success": ok, "state": x.s[0].copy(), "u": x.u[0].copy()}
        return obs[0].copy(), float(rew[0]), term, trunc, info

    def _draw_noise(self) -> None:
        x = self._x
        if x.noisy:
            x.noise[0] = self._noise_rng.standard_normal(x.n) * x.noise_std
