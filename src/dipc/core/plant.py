"""The plant contract: physics for the closed loop and for people.

A :class:`Plant` names a module of compiled kernels (the closed loop of :mod:`dipc.loop`
imports them) and gives them a Python face. Kernels, on tuples of floats (``p`` parameters in
``param_fields`` order, ``s`` state, ``u`` inputs):

=========================== ===================================================================
``N_STATE``, ``N_INPUT``     the sizes, as module constants
``param_tuple(a)``           parameter array → tuple
``state_tuple(a)``           state array → tuple
``input_tuple(a)``           input array → tuple; ``store_input(a, u)`` the reverse
``deriv(p, s, u)``           the state derivative
``rk4_step(p, s, u, h)``     one classical RK4 step with ``u`` held
``energy(p, s)``             (kinetic, potential) energy
=========================== ===================================================================

Which coordinates are actuated is the plant's (``actuated``: the state entry each input drives,
so the actuation matrix follows), and so are the entries that limits apply to (``limits``:
``{"rail": 0, "joint1": 2}``: the simulator's rail bounds state 0, its joint-1 limits state 2).
"""

from __future__ import annotations

import importlib
import math

import numpy as np

from ..errors import ConfigError, StateError, field_error
from .spaces import Space

#: why a run stopped, by code: the closed loop's own two, one per limit kind, and the
#: controller's own stop (a controller that watches for an outcome, as the ROA study's does)
REASONS = ("duration", "non_finite", "rail_limit", "joint1_limit", "joint2_limit",
           "joint3_limit", "controller_stop")
#: the stop-reason code of each limit kind (index into :data:`REASONS`)
LIMIT_REASONS = {"rail": 2, "joint1": 3, "joint2": 4, "joint3": 5}


class Plant:
    """A plant: its spaces, parameters, kernels, and Python faces of the kernels.

    ``params`` is the default parameter object (anything with ``as_array()`` in
    ``param_fields`` order, ``replace(**changes)`` and ``as_dict()``); ``presets`` maps preset
    names to parameter objects; ``make_params(**values)`` builds a validated parameter object.
    """

    def __init__(self, name: str, kernels: str, state: Space, inputs: Space,
                 param_fields: tuple[str, ...], params, presets: dict, make_params,
                 actuated: tuple[int, ...], limits: dict[str, int], description: str = "",
                 start=None):
        self.name = name
        self.kernels = kernels
        self.state = state
        self.inputs = inputs
        self.param_fields = tuple(param_fields)
        self.params = params
        self.presets = dict(presets)
        self.make_params = make_params
        self.actuated = tuple(actuated)
        self.limits = dict(limits)
        self.description = description
        #: the start a run takes when none is given (the DIPC: the paper's (34); else hanging)
        self.start = tuple(float(v) for v in (state.target if start is None else start))

    def __repr__(self) -> str:
        return f"<Plant {self.name}: {len(self.state)} states, {len(self.inputs)} inputs>"

    # ---- parameter sets -------------------------------------------------------------------
    @property
    def preset_names(self) -> tuple[str, ...]:
        """The names :meth:`preset` knows: ``"default"`` (the default parameters) and the presets."""
        return tuple(dict.fromkeys(("default",) + tuple(self.presets)))

    def preset(self, name: str):
        """A named parameter set; ``"default"`` is :attr:`params` unless a preset has that name."""
        if name in self.presets:
            return self.presets[name]
        if name == "default":
            return self.params
        raise field_error(ConfigError, "preset", name, "one of " + ", ".join(self.preset_names))

    # ---- kernels and arrays ---------------------------------------------------------------
    @property
    def k(self):
        """The kernel module."""
        return importlib.import_module(self.kernels)

    @property
    def n_state(self) -> int:
        return len(self.state)

    @property
    def n_input(self) -> int:
        return len(self.inputs)

    @property
    def actuation(self) -> np.ndarray:
        """B: (number of coordinates × inputs), 1 where input i drives coordinate j."""
        b = np.zeros((self.n_state // 2, self.n_input))
        for i, j in enumerate(self.actuated):
            b[j // 2, i] = 1.0
        return b

    def param_array(self, params=None) -> np.ndarray:
        return (self.params if params is None else params).as_array()

    def check_state(self, state, name: str = "state") -> np.ndarray:
        n = self.n_state
        try:
            s = np.asarray(state, dtype=np.float64)
        except (TypeError, ValueError):
            s = None
        if s is None or s.shape != (n,):
            raise field_error(StateError, name, state, f"{n} numbers {self._names()}") from None
        for j in range(n):
            if not math.isfinite(s[j]):
                raise field_error(StateError, f"{name}.{self.state.names[j]}", float(s[j]), "finite")
        return s

    def _names(self) -> str:
        return "(" + ", ".join(self.state.symbols) + ")"

    def box(self, rail: float = math.inf, joint_limits: dict | None = None):
        """(lo, hi, why) arrays of the state box the closed loop stops at (made once per set of
        limits: treat them as read-only)."""
        key = (float(rail), tuple(sorted((k, tuple(v)) for k, v in (joint_limits or {}).items())))
        cache = self.__dict__.setdefault("_boxes", {})
        if key in cache:
            return cache[key]
        n = self.n_state
        lo, hi = np.full(n, -math.inf), np.full(n, math.inf)
        why = np.zeros(n, dtype=np.int64)
        rails = {"rail": (-rail, rail)} if "rail" in self.limits else {}
        for kind, (a, b) in {**rails, **(joint_limits or {})}.items():
            if kind not in self.limits:
                raise field_error(ConfigError, kind, (a, b), f"a limit of {self.name}: "
                                  + ", ".join(sorted(self.limits)))
            j = self.limits[kind]
            lo[j], hi[j], why[j] = a, b, LIMIT_REASONS[kind]
        cache[key] = lo, hi, why
        return cache[key]

    # ---- Python faces -----------------------------------------------------------------------
    def derivative(self, state, u, params=None) -> np.ndarray:
        """ṡ = f(s, u) from the plant's kernel."""
        s = self.check_state(state)
        pt = tuple(self.param_array(params))
        return np.array(self.k.deriv(pt, tuple(s), tuple(float(v) for v in np.atleast_1d(u))))

    def energy(self, state, params=None) -> tuple[float, float]:
        """(kinetic, potential) energy [J] (potential zero at the base's height)."""
        s = self.check_state(state)
        t, v = self.k.energy(tuple(self.param_array(params)), tuple(s))
        return float(t), float(v)

    def linearize(self, state=None, u=None, params=None, eps: float = 1e-6):
        """(A, B) of ṡ ≈ A·(s − s*) + B·(u − u*) about (s*, u*) (default: the target, u = 0), by
        central differences of the derivative kernel (error O(eps²))."""
        s0 = np.array(self.state.target if state is None else self.check_state(state), dtype=float)
        u0 = np.zeros(self.n_input) if u is None else np.asarray(u, dtype=float)

        def jacobian(f, x0, n):   # column j: the central difference along the j-th entry
            cols = [(f(x0 + d) - f(x0 - d)) / (2 * eps) for d in eps * np.eye(n)]
            return np.column_stack(cols) if cols else np.empty((self.n_state, 0))

        return (jacobian(lambda s: self.derivative(s, u0, params), s0, self.n_state),
                jacobian(lambda u: self.derivative(s0, u, params), u0, self.n_input))

    def positions(self, state, params=None) -> np.ndarray:
        """The points a drawing connects (base, joints, tips) as a (points, 2) array."""
        s = self.check_state(state)
        flat = self.k.positions(tuple(self.param_array(params)), tuple(s))
        return np.array(flat, dtype=float).reshape(-1, 2)
