"""The native vector environment behind stable-baselines3's ``VecEnv`` interface.

stable-baselines3 (SB3) does not take Gymnasium's vector environments: its algorithms wrap
anything that is not one of its own ``VecEnv`` in a ``DummyVecEnv`` of *one* environment.
:func:`sb3_vec_env` gives the native vector env (one compiled call per step for all
sub-environments) as an SB3 ``VecEnv``::

    from stable_baselines3 import SAC
    from dipc.envs.sb3 import sb3_vec_env

    venv = sb3_vec_env("dipc/DIPCSwingUp-v0", num_envs=16, seed=0)
    SAC("MlpPolicy", venv).learn(100_000)

SB3's conventions, as its ``DummyVecEnv`` keeps them (and the tests compare with it):

=========================  =======================================================================
``reset()``                the observations only (``reset_infos`` holds the infos); seeds given
                           by ``seed(s)`` (sub-env i gets s + i) and ``set_options`` apply once
``step(actions)``          ``(obs, rewards, dones, infos)``: ``dones`` = terminated or truncated;
                           rewards float32; ``infos`` a list of one dict per sub-env
autoreset                  in the same step: a sub-env that ends returns its *new* first
                           observation; ``infos[i]["terminal_observation"]`` is the last one
``TimeLimit.truncated``    in every info: truncated and not terminated (the time limit, not the
                           rail)
``success``                in every info: the state is balanced (for an ended sub-env: its final
                           state)
=========================  =======================================================================

:class:`SB3Adapter` holds that logic without importing SB3 (tested without it);
:func:`sb3_vec_env` needs ``pip install 'dipc[rl]'`` (stable-baselines3, which needs PyTorch:
``pip install torch --index-url https://download.pytorch.org/whl/cpu`` first keeps it to the
CPU build).
"""

from __future__ import annotations

import functools
import numbers

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from ..errors import ConfigError, field_error


class SB3Adapter:
    """SB3's ``VecEnv`` protocol on a :class:`~dipc.envs.PlantVectorEnv` in ``SAME_STEP`` mode.

    Every sub-environment shares the vector env's settings, so :meth:`get_attr` gives the
    vector env's attribute for each index and :meth:`set_attr` and :meth:`env_method` are
    refused (one line).
    """

    def __init__(self, venv):
        base = getattr(venv, "unwrapped", venv)
        if base.metadata.get("autoreset_mode") is not AutoresetMode.SAME_STEP:
            raise field_error(ConfigError, "venv", type(base).__name__,
                              "a dipc vector env made with autoreset_mode='same_step'")
        self.venv = venv
        self._base = base
        self.num_envs = base.num_envs
        self.observation_space = base.single_observation_space
        self.action_space = base.single_action_space
        self.render_mode = None
        self.metadata = {"render_modes": []}
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._seeds = [None] * self.num_envs
        self._options = [{} for _ in range(self.num_envs)]
        self._actions = None

    # ---- the protocol --------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int]:
        """Seeds for the next :meth:`reset`: sub-env i gets ``seed + i`` (None: a fresh one)."""
        seed = int(np.random.default_rng().integers(0, 2**32 - 1)) if seed is None else seed
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
            raise field_error(ConfigError, "seed", seed, "None or an integer")
        self._seeds = [int(seed) + i for i in range(self.num_envs)]
        return list(self._seeds)

    def set_options(self, options=None) -> None:
        """Reset options for the next :meth:`reset` (one dict for all, or one per sub-env; the
        sub-envs share one start distribution, so a list must hold equal dicts)."""
        options = {} if options is None else options
        self._options = ([dict(options)] * self.num_envs if isinstance(options, dict)
                         else [dict(o or {}) for o in options])
        if len(self._options) != self.num_envs:
            raise field_error(ConfigError, "options", options,
                              f"a dict or a list of {self.num_envs} dicts")

    def reset(self) -> np.ndarray:
        opts = self._options[0]
        if any(o != opts for o in self._options):
            raise field_error(ConfigError, "options", self._options,
                              "the same dict for every sub-env (they share one start distribution)")
        obs, info = self.venv.reset(seed=list(self._seeds), options=opts or None)
        self.reset_infos = [{"success": bool(info["success"][i])} for i in range(self.num_envs)]
        self._seeds = [None] * self.num_envs
        self._options = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions) -> None:
        self._actions = np.asarray(actions, dtype=np.float64)

    def step_wait(self):
        if self._actions is None:
            raise field_error(ConfigError, "step_wait", "before step_async", "step_async(actions) first")
        actions, self._actions = self._actions, None
        obs, rew, term, trunc, info = self.venv.step(actions)
        dones = term | trunc
        infos = [{"success": bool(ok), "TimeLimit.truncated": bool(tr and not te)}
                 for ok, te, tr in zip(info["success"], term, trunc, strict=True)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["success"] = bool(info["final_info"]["success"][i])
            self.reset_infos[i] = {"success": bool(info["success"][i])}
        return obs, rew.astype(np.float32), dones, infos

    def step(self, actions):
        self.step_async(actions)
        return self.step_wait()

    def close(self) -> None:
        self.venv.close()

    # ---- attributes: the sub-envs share the vector env's ---------------------------------------
    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [int(indices)] if isinstance(indices, numbers.Integral) else [int(i) for i in indices]

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self._base, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        raise field_error(ConfigError, "set_attr", attr_name,
                          "nothing: the sub-envs share their settings (make a new env instead)")

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list:
        raise field_error(ConfigError, "env_method", method_name,
                          "nothing: the sub-envs are rows of one compiled step, not objects")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> list:
        return [None for _ in range(self.num_envs)]

    def render(self, mode=None):
        return None


@functools.cache
def _vec_env_class():
    """:class:`SB3Adapter` as a subclass of SB3's ``VecEnv`` (made once, when SB3 is there)."""
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        raise ImportError("dipc.envs.sb3.sb3_vec_env needs stable-baselines3: pip install "
                          "'dipc[rl]' (install PyTorch's CPU build first to keep it small)") from None

    class DipcVecEnv(SB3Adapter, VecEnv):
        """:class:`SB3Adapter` as an SB3 ``VecEnv`` (its wrappers and algorithms take it; the
        adapter's ``__init__``, first in the order of bases, is the one that runs)."""

    return DipcVecEnv


def sb3_vec_env(env_id: str = "dipc/DIPCSwingUp-v0", num_envs: int = 8, *, seed: int | None = None,
                threads: int | None = None, **settings):
    """A stable-baselines3 ``VecEnv`` of ``num_envs`` sub-envs of ``env_id`` (any dipc env id;
    ``settings`` as for ``gymnasium.make``), stepped by the native vector env; ``seed`` is passed
    to :meth:`~SB3Adapter.seed` (sub-env i gets seed + i at the first reset)."""
    cls = _vec_env_class()   # (importing dipc.envs, this module's package, registered the ids)
    venv = gym.make_vec(env_id, num_envs=num_envs, autoreset_mode="same_step", threads=threads,
                        **settings)
    out = cls(venv)
    if seed is not None:
        out.seed(seed)
    return out
