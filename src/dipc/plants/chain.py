"""Planar chains: one description from which every plant's equations are derived.

A :class:`Chain` is a cart on a rail (or a fixed base) carrying ``n_links`` rigid links in a
vertical plane, joined end to end by revolute joints. The conventions are the DIPC's (ERRATA
preamble of the paper, ``tests/_sympy_model.py``):

* gravity along −Y; the base (the cart's point, or the fixed pivot) at height 0, where the
  potential energy is zero;
* θ1 is the angle of link 1 from +X, counter-clockwise positive (upright π/2, hanging −π/2);
  every further θi is **relative** to link i−1 (0 = straight on it);
* joint 1 is at the base, joint i+1 at the tip of link i (length l_i); the centre of mass of
  link i lies at distance d_i from its own joint along the link; I_i is link i's moment of
  inertia about its centre of mass;
* a cart has mass m0 and viscous rail friction b0 (force −b0·ẋ);
* a chain with ``drives`` (every shipped chain but the DIPC, whose parameter fields are the
  paper's and stable) has at each joint i a motor's rotor of inertia Ir_i geared by gr_i, carried
  by the body before the joint (the cart or the ground for joint 1, link i−1 else): the rotor
  turns at φ̇_{i−1} − gr_i·θ̇_i (φ̇_{i−1} = θ̇1 + … + θ̇_{i−1}, 0 for joint 1), adding
  ½·Ir_i·(φ̇_{i−1} − gr_i·θ̇_i)² to T. On the two-link arm with one Ir and one gr this is
  DFKI's model (``double_pendulum/model/plant.py``, formulas "UnderactuatedLecture"):
  gr²·Ir + Ir on M[0,0], gr²·Ir on M[1,1], −gr·Ir off the diagonal (the minus: their rotor 2
  turns against joint 2's rate). And a joint friction torque b_i·θ̇_i + cf_i·atan(kf·θ̇_i)
  opposing θ̇_i (DFKI's form, kf = 100 s/rad there; beside the rig's Coulomb/viscous friction of
  :mod:`dipc.rig`). All of these default to zero (kf to 100), which leaves a chain's rigid
  dynamics bit for bit;
* the input j acts on the j-th actuated generalized coordinate (cart force on x, torque between
  link i−1 — or the cart, or the ground — and link i on θi, which does the work τi·θ̇i), so
  M(q)·q̈ + h(q, q̇) = B·u with B the 0/1 actuation matrix.

The state interleaves coordinate and rate: (x, ẋ, θ1, θ̇1, …) with a cart, (θ1, θ̇1, …) without.

:func:`derive` builds the symbolic model with SymPy (a development dependency, imported lazily);
``python -m dipc.plants.generate`` turns it into the committed kernels of
``dipc.plants.generated``. :func:`load_presets` reads a plant's parameter sets from
``dipc/plants/params/<name>.toml``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from .._util.values import toml_loads
from ..errors import ConfigError, ParameterError, field_error

#: where the parameter files live (shipped as package data)
PARAMS_DIR = Path(__file__).resolve().parent / "params"

_BASES = ("cart", "fixed")


@dataclass(frozen=True)
class Chain:
    """A planar chain: ``base`` "cart" or "fixed", ``n_links`` links, and ``actuated``, one flag
    per generalized coordinate in order (the cart's x if any, then θ1 … θn)."""

    name: str
    base: str
    n_links: int
    actuated: tuple[bool, ...]
    #: rotor inertia and joint friction at every joint (fields Ir_i, gr_i, b_i, cf_i, kf)
    drives: bool = True
    #: the chain whose parameter file this one shares (an actuation variant of it); "" its own
    family: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise field_error(ConfigError, "name", self.name, "a Python identifier")
        if self.base not in _BASES:
            raise field_error(ConfigError, "base", self.base, "one of " + ", ".join(_BASES))
        if isinstance(self.n_links, bool) or not isinstance(self.n_links, int) \
                or not 1 <= self.n_links <= 6:
            raise field_error(ConfigError, "n_links", self.n_links, "an integer in 1…6")
        act = tuple(self.actuated)
        if len(act) != self.n_q or not all(isinstance(a, bool) for a in act):
            raise field_error(ConfigError, "actuated", self.actuated,
                              f"{self.n_q} booleans (one per generalized coordinate)")
        if not any(act):
            raise field_error(ConfigError, "actuated", self.actuated, "at least one True")
        object.__setattr__(self, "actuated", act)

    def variant(self, name: str, actuated: tuple[bool, ...]) -> Chain:
        """The same arms with other joints driven (the pendubot and the acrobot of the
        two-link arm): one description, one parameter file, its own kernels."""
        return Chain(name, self.base, self.n_links, actuated, self.drives, self.params_file)

    @property
    def params_file(self) -> str:
        """The name of the parameter file (``params/<name>.toml``) this chain reads."""
        return self.family or self.name

    # ---- layout --------------------------------------------------------------------------
    @property
    def has_cart(self) -> bool:
        return self.base == "cart"

    @property
    def n_q(self) -> int:
        """Number of generalized coordinates."""
        return self.n_links + (1 if self.has_cart else 0)

    @property
    def n_state(self) -> int:
        return 2 * self.n_q

    @property
    def n_input(self) -> int:
        return sum(self.actuated)

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Code names of the generalized coordinates: ("x", "th1", …) or ("th1", …)."""
        return (("x",) if self.has_cart else ()) + tuple(f"th{i}" for i in range(1, self.n_links + 1))

    @property
    def state_names(self) -> tuple[str, ...]:
        """Code names of the state entries, coordinate then rate: ("x", "xd", "th1", "th1d", …)."""
        return tuple(n for q in self.coordinates for n in (q, q + "d"))

    @property
    def angle_mask(self) -> tuple[bool, ...]:
        """Which state entries are angles (θi; not x and not the rates)."""
        return tuple(n.startswith("th") and not n.endswith("d") for n in self.state_names)

    @property
    def actuation(self) -> tuple[tuple[int, ...], ...]:
        """The actuation matrix B (N_Q × N_INPUT, 0/1): input j drives the j-th actuated
        coordinate."""
        cols = [i for i, a in enumerate(self.actuated) if a]
        return tuple(tuple(1 if i == c else 0 for c in cols) for i in range(self.n_q))

    @property
    def input_coordinates(self) -> tuple[str, ...]:
        """The coordinate each input drives, in input order."""
        return tuple(q for q, a in zip(self.coordinates, self.actuated, strict=True) if a)

    # ---- parameters ----------------------------------------------------------------------
    @property
    def param_fields(self) -> tuple[str, ...]:
        """Parameter names in kernel order: m0 (cart), m1…mn, l1…ln, d1…dn, I1…In, g, b0 (cart),
        then with ``drives`` Ir1…Irn, gr1…grn, b1…bn, cf1…cfn, kf.

        For the DIPC this is exactly :data:`dipc.params.PARAM_FIELDS`."""
        idx = range(1, self.n_links + 1)
        links = tuple(f"{k}{i}" for k in ("m", "l", "d", "I") for i in idx)
        cart = ("m0",) if self.has_cart else ()
        return cart + links + ("g",) + (("b0",) if cart else ()) + self.drive_fields

    @property
    def drive_fields(self) -> tuple[str, ...]:
        """The rotor and joint-friction fields (empty without ``drives``)."""
        if not self.drives:
            return ()
        idx = range(1, self.n_links + 1)
        return tuple(f"{k}{i}" for k in ("Ir", "gr", "b", "cf") for i in idx) + ("kf",)

    @property
    def drive_defaults(self) -> dict[str, float]:
        """The values a parameter file may leave out: all zero, kf = 100 s/rad (DFKI's)."""
        return {f: (KF_DEFAULT if f == "kf" else 0.0) for f in self.drive_fields}

    @property
    def param_units(self) -> dict[str, str]:
        units = {"m": "kg", "l": "m", "d": "m", "I": "kg·m²", "g": "m/s²", "b0": "N·s/m",
                 "Ir": "kg·m²", "gr": "1", "b": "N·m·s/rad", "cf": "N·m", "kf": "s/rad"}
        return {f: units.get(f, units.get(f.rstrip("0123456789"))) for f in self.param_fields}

    @property
    def upright(self) -> tuple[float, ...]:
        """The upright equilibrium (x = 0, θ1 = π/2, the other angles 0, at rest)."""
        return tuple(math.pi / 2 if n == "th1" else 0.0 for n in self.state_names)


#: the steepness of the joint friction's atan when a parameter set gives none (DFKI's 100)
KF_DEFAULT = 100.0

#: the chains shipped as generated plants
DIPC = Chain("dipc", "cart", 2, (True, True, False), drives=False)
#: the two-link arm with both joints driven (DFKI's double_pendulum); the pendubot and the
#: acrobot are its actuation variants
DOUBLE_PENDULUM = Chain("double_pendulum", "fixed", 2, (True, True))
PENDUBOT = DOUBLE_PENDULUM.variant("pendubot", (True, False))
ACROBOT = DOUBLE_PENDULUM.variant("acrobot", (False, True))
TRIPLE = Chain("triple", "cart", 3, (True, True, True, False))
SHIPPED: dict[str, Chain] = {c.name: c for c in (DIPC, DOUBLE_PENDULUM, PENDUBOT, ACROBOT,
                                                 TRIPLE)}


def shipped(name: str) -> Chain:
    """A shipped chain by name."""
    if name not in SHIPPED:
        raise field_error(ConfigError, "plant", name, "one of " + ", ".join(SHIPPED))
    return SHIPPED[name]


# ---- parameter files --------------------------------------------------------------------------

def load_presets(name: str) -> dict[str, dict[str, float]]:
    """The parameter presets of a shipped plant, ``{preset: {field: value}}``, from
    ``dipc/plants/params/<name>.toml`` (its ``[source]`` table is skipped; see
    :func:`load_source`). Every preset must give exactly the chain's parameter fields."""
    ch = shipped(name)
    fields = ch.param_fields
    data = _read_cached(ch.params_file)
    out: dict[str, dict[str, float]] = {}
    for preset, table in data.items():
        if preset == "source":
            continue
        where = f"{ch.params_file}.toml [{preset}]"
        if not isinstance(table, dict):
            raise field_error(ParameterError, where, table, "a table of " + ", ".join(fields))
        if extra := sorted(set(table) - set(fields)):
            raise field_error(ParameterError, f"{where} {extra[0]}", table[extra[0]],
                              "absent (fields: " + ", ".join(fields) + ")")
        table = {**ch.drive_defaults, **table}
        if missing := [f for f in fields if f not in table]:
            raise ParameterError(f"{where}: missing {', '.join(missing)} "
                                 f"(fields: {', '.join(fields)})")
        for f in fields:
            v = table[f]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise field_error(ParameterError, f"{where} {f}", v, "a finite number")
        out[preset] = {f: float(table[f]) for f in fields}
    return out


def load_source(name: str) -> dict[str, str]:
    """The ``[source]`` table (citation, notes) of a plant's parameter file."""
    return dict(_read_cached(shipped(name).params_file).get("source", {}))


@functools.cache
def _read_cached(name: str) -> dict:
    """A parameter file's tables (cached, so read-only: the callers copy what they return)."""
    path = PARAMS_DIR / f"{name}.toml"
    if not path.is_file():
        raise field_error(ConfigError, "plant", name,
                          "a plant with a parameter file (" + ", ".join(
                              sorted(p.stem for p in PARAMS_DIR.glob("*.toml"))) + ")")
    return toml_loads(path.read_text(encoding="utf-8"), path.name)


# ---- the symbolic model ------------------------------------------------------------------------

class Derivation(SimpleNamespace):
    """The symbolic model of a chain (see :func:`derive`). Attributes:

    ``params`` (symbols, PARAM_FIELDS order), ``q``, ``qd``, ``qdd``, ``u`` (symbols), ``state``
    (interleaved), ``M`` (N_Q × N_Q), ``h`` (N_Q × 1: Coriolis, centrifugal, gravity, rail and
    joint friction, so that M·q̈ + h = B·u), ``B`` (actuation), ``T``, ``V`` (energies), ``L``
    (= T − V); the parts: ``M_rigid``, ``h_rigid``, ``T_rigid`` of the links alone, ``M_rotor``
    and ``T_rotor`` of the rotors, ``h_friction`` the joint friction (zero without ``drives``),
    ``points`` (list of (X, Y): the base, then the tip of every link) and ``trig`` (the partial
    angle sums whose sine and cosine the expressions use, as tuples of link indices).
    """


def _drive_terms(ch: Chain, par: dict, qd):
    """(M_rotor, h_friction): the rotors' constant mass matrix Σ Ir_i·a_i·a_iᵀ, a_i the rates
    that turn rotor i (φ̇_{i−1} − gr_i·θ̇_i), and the joint friction b_i·θ̇_i + cf_i·atan(kf·θ̇_i)
    (zeros without ``drives``)."""
    import sympy as sp

    nq, off = ch.n_q, (1 if ch.has_cart else 0)
    Mr, f = sp.zeros(nq, nq), sp.zeros(nq, 1)
    if not ch.drives:
        return Mr, f
    for i in range(1, ch.n_links + 1):
        a = sp.Matrix([int(off <= r < off + i - 1) for r in range(nq)])   # θ̇1 … θ̇_{i−1}
        a[off + i - 1] = -par[f"gr{i}"]
        Mr += par[f"Ir{i}"] * (a * a.T)
        rate = qd[off + i - 1]
        f[off + i - 1] = par[f"b{i}"] * rate + par[f"cf{i}"] * sp.atan(par["kf"] * rate)
    return Mr.applyfunc(sp.expand), f


def _angle_sum(th, a: int, b: int):
    """θa + … + θb (1-based, inclusive) as a SymPy expression."""
    return sum(th[a - 1:b], start=0)


def _symbols(ch: Chain):
    """The chain's SymPy symbols: (parameters, {field: symbol}, q, q̇, q̈, u), each a tuple."""
    import sympy as sp

    def symbols(names):
        return tuple(sp.symbols(" ".join(names), real=True, seq=True))

    P = symbols(ch.param_fields)
    par = dict(zip(ch.param_fields, P, strict=True))
    q, qd, qdd = (symbols(c + tail for c in ch.coordinates) for tail in ("", "d", "dd"))
    return P, par, q, qd, qdd, symbols(f"u{j}" for j in range(1, ch.n_input + 1))


def _mass_matrix(ch: Chain, par: dict, th):
    """M(q) assembled from the centres of mass' velocities on the links' unit vectors
    (:func:`derive`): Σ over bodies of m·JᵀJ + I·JωᵀJω, expanded."""
    import sympy as sp

    n, nq = ch.n_links, ch.n_q
    off = 1 if ch.has_cart else 0
    m, ln, dd, inertia = ([par[f"{k}{i}"] for i in range(1, n + 1)] for k in ("m", "l", "d", "I"))

    def unit_dot(a: int, b: int):  # of ê_X (−1) and the links' e_k⊥ (0-based links)
        lo, hi = min(a, b), max(a, b)
        if lo == hi:
            return sp.Integer(1)
        if lo < 0:   # ê_X · e_k⊥ = −sin φ_k
            return -sp.sin(_angle_sum(th, 1, hi + 1))
        return sp.cos(_angle_sum(th, lo + 2, hi + 1))   # e_a⊥ · e_b⊥ = cos(φa − φb)

    def dot(ta, tb):   # of two columns, each a list of (unit vector, coefficient)
        return sum((ra * rb * unit_dot(a, b) for a, ra in ta for b, rb in tb), start=sp.Integer(0))

    # M = Σ over bodies of m·JᵀJ (+ I·JωᵀJω); J_v of COM i w.r.t. q as a list of "vector" terms
    M = sp.zeros(nq, nq)
    if ch.has_cart:
        M[0, 0] += par["m0"]
    for i in range(n):
        rho = [ln[k] for k in range(i)] + [dd[i]]
        # column of q_j: cart → ê_X; θ_j → Σ_{k=j-1..i} ρ_k e_k⊥ (θ_j moves links j…n)
        cols = [[(-1, 1)]] * off + [[(k, rho[k]) for k in range(j, i + 1)] for j in range(n)]
        M += m[i] * sp.Matrix([[dot(a, b) for b in cols] for a in cols])
        # rotation: φ̇_i = Σ_{j ≤ i} θ̇_j
        M[off:off + i + 1, off:off + i + 1] += inertia[i] * sp.ones(i + 1, i + 1)
    return M.applyfunc(sp.expand)


def _potential(ch: Chain, par: dict, q, th):
    """(V = Σ m_i·g·Y_i, the points for drawing: the base, then each link's end)."""
    import sympy as sp

    px, py = (q[0] if ch.has_cart else sp.Integer(0)), sp.Integer(0)
    V, points = sp.Integer(0), [(px, py)]
    for i in range(1, ch.n_links + 1):
        phi = _angle_sum(th, 1, i)
        V += par[f"m{i}"] * par["g"] * (py + par[f"d{i}"] * sp.sin(phi))   # m_i·g·Y_i
        px, py = px + par[f"l{i}"] * sp.cos(phi), py + par[f"l{i}"] * sp.sin(phi)
        points.append((px, py))
    return sp.expand(V), points


def _lagrange(L, q, qd, qdd):
    """(M, h) of Lagrange's equations of ``L``: d/dt ∂L/∂q̇ − ∂L/∂q = M·q̈ + h, with
    d/dt ∂L/∂q̇ = Σ_k ∂²L/∂q̇∂q_k q̇_k + Σ_k ∂²L/∂q̇∂q̇_k q̈_k."""
    import sympy as sp

    eom = []
    for i in range(len(q)):
        p_i = sp.diff(L, qd[i])
        ddt = sum((sp.diff(p_i, q[k]) * qd[k] + sp.diff(p_i, qd[k]) * qdd[k]
                   for k in range(len(q))), start=sp.Integer(0))
        eom.append(sp.expand(ddt - sp.diff(L, q[i])))
    eom = sp.Matrix(eom)
    Mq = eom.jacobian(sp.Matrix(qdd))
    return Mq, sp.Matrix(sp.expand(eom - Mq * sp.Matrix(qdd)))


@functools.cache
def derive(ch: Chain) -> Derivation:
    """The Lagrangian model of a chain, built with SymPy.

    The kinetic energy is assembled from the velocity of each centre of mass written on the
    links' unit vectors e_k = (cos φk, sin φk), φk = θ1 + … + θk:

        v_i = ẋ·ê_X + Σ_{k ≤ i} ρ_ik·φ̇_k·e_k⊥,   ρ_ik = l_k (k < i), d_i (k = i),

    so that e_a⊥·e_b⊥ = cos(φa − φb) = cos(θ_{a+1} + … + θ_b) and ê_X·e_k⊥ = −sin φk appear as
    single cosines and sines of partial angle sums (no trigonometric simplification needed).
    T = ½·m0·ẋ² + Σ ½·m_i·|v_i|² + ½·I_i·φ̇_i² = ½·q̇ᵀM(q)q̇, V = Σ m_i·g·Y_i, L = T − V, and
    Lagrange's equations d/dt ∂L/∂q̇ − ∂L/∂q = B·u − b0·ẋ·ê_x give M·q̈ + h = B·u.
    """
    import sympy as sp

    n, nq = ch.n_links, ch.n_q
    P, par, q, qd, qdd, u = _symbols(ch)
    th = q[1:] if ch.has_cart else q   # the links' angles
    M = _mass_matrix(ch, par, th)
    qdv = sp.Matrix(qd)
    T = sp.expand((qdv.T * M * qdv)[0] / 2)
    V, points = _potential(ch, par, q, th)
    Mq, h = _lagrange(T - V, q, qd, qdd)
    if ch.has_cart:
        h[0] = h[0] + par["b0"] * qd[0]
    assert sp.expand(Mq - M) == sp.zeros(nq, nq), "M from Lagrange differs from the assembly"
    M_rotor, h_friction = _drive_terms(ch, par, qd)
    T_rotor = sp.expand((qdv.T * M_rotor * qdv)[0] / 2)
    return Derivation(
        chain=ch, params=tuple(P), q=q, qd=qd, qdd=qdd, u=u, th=th, V=V, points=points,
        state=tuple(s for pair in zip(q, qd, strict=True) for s in pair),
        M_rigid=M, h_rigid=h, T_rigid=T, M_rotor=M_rotor, h_friction=h_friction, T_rotor=T_rotor,
        M=(M + M_rotor).applyfunc(sp.expand), h=h + h_friction, T=T + T_rotor, L=T + T_rotor - V,
        B=sp.Matrix(ch.actuation) if ch.n_input else sp.zeros(nq, 0),
        trig=tuple((a, b) for a in range(1, n + 1) for b in range(a, n + 1)))
