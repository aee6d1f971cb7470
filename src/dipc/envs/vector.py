"""The native vector environment: every sub-environment stepped in one compiled call."""

from __future__ import annotations

import numbers

import gymnasium as gym
import numba
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .._util.threads import call_threaded
from ..errors import ConfigError, field_error
from ._common import Packed, centres, checked_actions, noise_stream, observation_layout, start_state
from .kernels import step_module
from .settings import EnvSettings, _integer, check_memory

#: sensor-noise rows each sub-environment draws at a time (one row per step)
NOISE_CHUNK = 256


class PlantVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` environments of one setting, stepped together (``gymnasium.make_vec``).

    Sub-environment ``i`` of ``reset(seed=s)`` is the single environment of ``reset(seed=s +
    i)``: the same start, the same sensor noise, the same trajectory for the same actions.
    ``autoreset_mode`` (declared in ``metadata``): ``NEXT_STEP`` (Gymnasium's default): the
    step after a sub-environment ends resets it, ignores its action and returns its first
    observation with reward 0; ``SAME_STEP``: the step that ends it returns its new first
    observation, the final one in ``info["final_obs"]`` and the final step's info in
    ``info["final_info"]`` (each with its ``_`` mask), as Gymnasium's own vector envs do.
    ``threads``: numba threads per step (default numba's count; 1 runs the serial kernel).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, render_mode=None, threads: int | None = None,
                 autoreset_mode=AutoresetMode.NEXT_STEP, **settings):
        modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
        # the enum, its value ('SameStep') or its name in any case ('same_step')
        names = {k: m for m in modes for k in (m.value.lower(), m.name.lower())}
        mode = (autoreset_mode if autoreset_mode in modes
                else names.get(autoreset_mode.lower()) if isinstance(autoreset_mode, str) else None)
        if mode is None:
            raise field_error(ConfigError, "autoreset_mode", autoreset_mode,
                              "AutoresetMode.NEXT_STEP or SAME_STEP ('next_step', 'same_step')")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self._same_step = mode is AutoresetMode.SAME_STEP

        rows = _integer("num_envs", num_envs, 1)
        most = numba.config.NUMBA_NUM_THREADS
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, numbers.Integral)
                                    or not 1 <= threads <= most):
            raise field_error(ConfigError, "threads", threads, f"None or an integer from 1 to {most}")
        self.threads = None if threads is None else int(threads)
        if render_mode is not None:
            raise field_error(ConfigError, "render_mode", render_mode, "None")
        self.settings = EnvSettings.of(**settings)
        check_memory(self.settings, rows, "num_envs", num_envs, NOISE_CHUNK)
        self.plant = self.settings.model
        self.dt = self.settings.dt
        self.num_envs = rows
        self.render_mode = None
        self.obs_names, _, high = observation_layout(self.plant)
        m = self.plant.n_input
        self.single_observation_space = gym.spaces.Box(-high, high, dtype=np.float64)
        self.single_action_space = gym.spaces.Box(-np.ones(m), np.ones(m), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._mod = step_module(self.plant)
        self._x = Packed(self.settings, self.num_envs)
        self._ended = 0            # episodes the last step ended (their rows restart next step)
        self._mask = np.ones(self.num_envs, dtype=np.bool_)
        self._rngs: list = [None] * self.num_envs
        self._noise_rngs: list = [None] * self.num_envs
        self._started = False
        # the centre of the settings' start distribution when it is a state plus uniform noise
        self._centre = centres(self.plant).get(self.settings.start)
        self._chunk = np.zeros((self.num_envs, NOISE_CHUNK, self._x.n if self._x.noisy else 0))
        self._pos = np.full(self.num_envs, NOISE_CHUNK)  # each one's next row in its chunk

    @property
    def states(self) -> np.ndarray:
        """The sub-environments' true states (a copy)."""
        return self._x.s.copy()

    def reset(self, *, seed=None, options=None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, numbers.Integral) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise field_error(ConfigError, "seed", seed, f"None, an integer or {self.num_envs} integers")
        x = self._x
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
                self._noise_rngs[i] = noise_stream(self._rngs[i])
                self._pos[i] = NOISE_CHUNK  # fresh noise from the (re)seeded stream
        for i in range(self.num_envs):
            self._restart(i, options)
        x.done[:] = True            # observe only
        self._draw_noise()
        obs, _, _, _, ok, _ = self._call(np.zeros((self.num_envs, x.m)))
        self._ended = 0
        self._started = True
        return obs, self._info(ok)

    def _restart(self, i: int, options=None) -> None:
        x = self._x
        if options is None and self._centre is not None:
            # an autoreset to the settings' hanging or upright start: start_state's draw
            # (the same call on the same generator), without its checks (7 µs, not 23)
            w = self.settings.start_noise
            x.s[i] = self._centre + self._rngs[i].uniform(-w, w, x.n)
        else:
            x.s[i] = start_state(self.settings, self._rngs[i], options)
        x.hist[i] = x.s[i]
        x.k[i] = 0

    def step(self, actions):
        """One compiled call for every sub-environment; those the previous step ended restart
        (their actions are ignored, reward 0, NEXT_STEP autoreset)."""
        if not self._started:
            raise field_error(ConfigError, "step", "before reset", "reset() first")
        x = self._x
        a = checked_actions(actions, x.a.shape, "actions")
        if self._ended:
            for i in np.flatnonzero(x.done):
                self._restart(int(i))
        self._draw_noise()
        obs, rew, term, trunc, ok, ended = self._call(a)   # (it refuses nothing the check passed)
        if self._same_step and ended:
            return obs, rew, term, trunc, self._reset_ended(obs, ok)
        self._ended = ended
        return obs, rew, term, trunc, self._info(ok)

    def _reset_ended(self, obs, ok) -> dict:
        """SAME_STEP: restart the rows this step ended and observe them (their sensor's next
        draw, as the single env's ``reset()``); ``obs`` and ``ok`` get their new first
        observation and success; returns the info with the final ones."""
        x = self._x
        ended = x.done.copy()
        idx = np.flatnonzero(ended)
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_info = {"success": ok.copy(), "_success": ended}
        for i in idx:
            final_obs[i] = obs[i].copy()
            self._restart(int(i))
        # observe only those rows: a small packed copy of them through the serial kernel
        sub = Packed(self.settings, len(idx))
        sub.s[:], sub.hist[:], sub.k[:] = x.s[idx], x.hist[idx], x.k[idx]
        if x.noisy:
            sub.noise[:] = self._noise_rows(idx) * x.noise_std
        sub.done[:] = True
        o, _, _, _, good, _ = sub.step(self._mod.step_rows, np.zeros((len(idx), x.m)))
        x.hist[idx] = sub.hist
        x.done[idx] = False
        obs[idx], ok[idx] = o, good
        self._ended = 0
        return {**self._info(ok), "final_obs": final_obs, "_final_obs": ended,
                "final_info": final_info, "_final_info": ended}

    def _call(self, actions):
        """The compiled step on every row: serial for one thread, else over ``threads``."""
        if self.threads == 1:
            return self._x.step(self._mod.step_rows, actions)
        return call_threaded(self.threads, self._x.step, self._mod.step_batch, actions)

    def _info(self, ok) -> dict:
        return {"success": ok, "_success": self._mask}

    def _noise_rows(self, rows) -> np.ndarray:
        """The next standard normal draw of each of ``rows``' sensors (rows × states); a row
        whose chunk is used up draws a new chunk first."""
        empty = rows[self._pos[rows] >= NOISE_CHUNK]
        for i in empty:
            self._chunk[i] = self._noise_rngs[i].standard_normal((NOISE_CHUNK, self.plant.n_state))
        self._pos[empty] = 0
        z = self._chunk[rows, self._pos[rows]]
        self._pos[rows] += 1
        return z

    def _draw_noise(self) -> None:
        if self._x.noisy:
            self._x.noise[:] = self._noise_rows(np.arange(self.num_envs)) * self._x.noise_std

    def close_extras(self, **kwargs):
        pass
