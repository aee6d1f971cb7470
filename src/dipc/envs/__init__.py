"""Gymnasium environments on the compiled core (``pip install 'dipc[gym]'``; docs/gym.md).

Importing this module registers, for every plant with a swing-up task, ``dipc/<Name>SwingUp-v0``
and ``dipc/<Name>Balance-v0`` (``DIPC``, ``Pendubot``, ``Triple``), each with a native vector
environment (``gymnasium.make_vec``). :class:`ControllerPolicy` turns a controller of the
registry into a policy on the observations.
"""

from __future__ import annotations

try:
    import gymnasium as _gym
except ImportError:  # pragma: no cover - exercised in a test by hiding gymnasium
    raise ImportError("dipc.envs needs Gymnasium: pip install 'dipc[gym]'") from None

from .policy import ControllerPolicy
from .settings import EnvSettings
from .single import PlantEnv
from .vector import PlantVectorEnv

__all__ = ["ControllerPolicy", "EnvSettings", "PlantEnv", "PlantVectorEnv", "ENV_IDS",
           "register_envs"]

#: the plants with a swing-up task, by the name in their environments' ids
PLANTS = {"DIPC": "dipc", "Pendubot": "pendubot", "Triple": "triple"}
#: every registered id
ENV_IDS = tuple(f"dipc/{name}{task}-v0" for name in PLANTS for task in ("SwingUp", "Balance"))


def register_envs() -> None:
    """Register every environment with Gymnasium (done on import; the package's Gymnasium entry
    point calls it too). Registering again changes nothing."""
    for name, plant in PLANTS.items():
        for task, key in (("SwingUp", "swingup"), ("Balance", "balance")):
            env_id = f"dipc/{name}{task}-v0"
            if env_id not in _gym.registry:
                _gym.register(env_id, entry_point="dipc.envs.single:PlantEnv",
                              vector_entry_point="dipc.envs.vector:PlantVectorEnv",
                              kwargs={"plant": plant, "task": key})


register_envs()
