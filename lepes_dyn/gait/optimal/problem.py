"""The tracking NLP over one periodic stride: cubic-spline collocation on a phase-wise mesh, built once.

Unknowns at each knot k = 0..N-1 of the mesh (:mod:`lepes_dyn.gait.optimal.mesh`: knots on the
contact events, interval k of length h_k): q, v, a (9 each), the joint torques tau (6) and the
force (Fx, Fz) of each contact point (l_heel, l_toe, r_heel, r_toe; zero by bounds where a point is
not loaded). Scaled for IPOPT: a by :data:`A_SCALE`, tau by tau_ref, lambda by M g
(:mod:`lepes_dyn.gait.optimal.options`).

The scheme. On each interval the acceleration of the collocated coordinates y = (c_x, c_z,
base_pitch, joints) is linear from a_k to a_{k+1}, so y is a cubic with continuous rate and
acceleration across knots (a C2 cubic spline), and the collocation equations are its exact
integrals:

- ``yd_{k+1} = yd_k + h_k (ydd_k + ydd_{k+1}) / 2``,
- ``y_{k+1} = y_k + h_k yd_k + h_k^2 (2 ydd_k + ydd_{k+1}) / 6``.

The second row is where this differs from trapezoidal collocation (``y_{k+1} = y_k + h_k (yd_k +
yd_{k+1}) / 2``): an acceleration alternating in sign from knot to knot moved no trapezoidal row
(the null mode of the former scheme), while here it moves every position row. The dense output
(:mod:`lepes_dyn.gait.optimal.dense`) evaluates the same cubic, so between the knots q, v, a are
one consistent motion (``dq/dt = v``, ``dv/dt = a``).

Constraints (every knot, the wrap included; knot N is knot 0 one stride on: ``q_N = q_0 + L e_x``,
``v_N = v_0``):

- equations of motion ``M a + h - S^T tau - J^T lambda = 0``, all 9 rows (nothing left on the
  base), armature included (:mod:`lepes_dyn.gait.optimal.dynamics`) [N, N m]; with a wearer's
  pitching trunk its wrench (prescribed world pitch per knot, ``Dynamics.trunk``) is added to the
  base rows;
- the collocation above. The translation is collocated on the centre of mass c (``cd = J_c v``,
  ``cdd = J_c a + Jdot_c v``), not on the pelvis, so that the discrete momentum balance is exact:
  summed over the periodic cycle the velocity rows give ``sum_k w_k cdd_k = 0`` with the trapezoidal
  weights ``w_k = (h_{k-1} + h_k) / 2``, so the weighted mean ground force is M g (vertical) and 0
  (horizontal) to round-off;
- contacts per :mod:`lepes_dyn.gait.optimal.mesh`: ``J_c v = 0`` of every point on the ground, height
  zero at its touch-down, force zero at touch-down and lift-off (``J_c a + Jdot_c v`` penalisable in the
  objective, not imposed: the mesh module says why);
- ``Fz >= 0`` (bound), ``|Fx| <= mu Fz`` at every loaded point; heel and toe of a foot off the
  ground at least the swing clearance profile;
- joint limits of the model (bounds), optional |tau| bounds, base_x of knot 0 fixed (the problem
  is otherwise invariant to a shift along x).

With designed assistance (``OCPOptions.assist``, :mod:`lepes_dyn.gait.optimal.assist`) the decision vector ends
with the actuators' joint-side torques tau_a (4 per knot, scaled by tau_ref), their drive-train rows are added
and the effort term is the wearer's (tau - tau_a); without it nothing of this is built.

Reuse (``OCPOptions.reuse``, what a sweep's cases run). The numbers of one case (the model's inertial data
through :func:`lepes_dyn.gait.optimal.dynamics.build_parametric`, the interval lengths, the stride time and
length, the reference, the knots' weights, the trunk's pitch) become the NLP's parameters ``p``, so the graph
holds only what fixes the structure: the tree and its geometry, the mesh's contact pattern, the options. Its
sha256 (:attr:`Problem.digest`) keys IPOPT's solver in the process, and a later case with the same digest skips
``nlpsol``'s expansion and derivatives, most of a case's CPU. Without reuse (``lepes gait``) the same numbers
are constants of the graph, as before: the two NLPs are one problem, and their solutions agree to the solver's
tolerance (tests/test_ocp_reuse.py).

The objective: time means over the stride (trapezoidal weights on the knots) of the tracking and
effort squares, the exact integrals of the squared rates of a, tau and lambda (linear on each
interval, so ``int (dx/dt)^2 = (x_{k+1} - x_k)^2 / h_k``) and the contact accelerations' squares; see
:mod:`lepes_dyn.gait.optimal.options`.
"""

from __future__ import annotations

import hashlib
import threading
from dataclasses import dataclass
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from .assist import AddRows
from .dynamics import N_BASE, POINTS, Dynamics, ParametricDynamics, build_parametric, inertial_vector
from .mesh import Mesh
from .options import A_REF, ACC_REF, SMOOTH_TIME, TAU_REF_ARM, OCPOptions

A_SCALE = 10.0  # [rad/s^2, m/s^2] decision variable a / A_SCALE
NQ = 9
NJ = NQ - N_BASE
NL = 2 * len(POINTS)


_X = TypeVar("_X", ca.MX, np.ndarray)  # a decision vector: CasADi's symbol or a numpy array


@dataclass(frozen=True)
class Layout:
    """Where each block sits in the decision vector, and the variable scales.

    ``na``: rows of the actuator-torque block tau_a (:mod:`lepes_dyn.gait.optimal.assist`: 4 with designed
    assistance, after the forces, scaled by tau_ref), 0 without it."""

    n: int
    tau_ref: float
    lam_ref: float
    na: int = 0

    @property
    def sizes(self) -> tuple[int, ...]:
        base = (NQ * self.n, NQ * self.n, NQ * self.n, NJ * self.n, NL * self.n)
        return base + ((self.na * self.n,) if self.na else ())

    @property
    def size(self) -> int:
        return sum(self.sizes)

    def split(
        self, x: _X, tau_ref: float | ca.MX | None = None, lam_ref: float | ca.MX | None = None
    ) -> tuple[_X, _X, _X, _X, _X]:
        """(Q, V, A, TAU, LAM) in SI units, each (rows, N), from x (numpy or CasADi); ``tau_ref``, ``lam_ref``:
        the scales to use instead of the layout's (symbols of an NLP's parameters)."""
        out: list[_X] = []
        start = 0
        tau_s = self.tau_ref if tau_ref is None else tau_ref
        lam_s = self.lam_ref if lam_ref is None else lam_ref
        for rows, size, scale in zip(
            (NQ, NQ, NQ, NJ, NL), self.sizes[:5], (1.0, 1.0, A_SCALE, tau_s, lam_s), strict=True
        ):
            out.append(self._block(x, start, rows, size, scale))
            start += size
        return out[0], out[1], out[2], out[3], out[4]

    def split_assist(self, x: _X, tau_ref: float | ca.MX | None = None) -> _X | None:
        """TA (na, N): the actuators' joint-side torques [N m] (None without it); ``tau_ref``: see :meth:`split`."""
        if not self.na:
            return None
        scale = self.tau_ref if tau_ref is None else tau_ref
        return self._block(x, sum(self.sizes[:5]), self.na, self.na * self.n, scale)

    def _block(self, x: _X, start: int, rows: int, size: int, scale: Any) -> _X:
        """Rows of x times ``scale``: a float, or a symbol (then x is one too)."""
        block = x[start : start + size]
        out: _X = scale * (ca.reshape(block, rows, self.n) if isinstance(x, ca.MX) else block.reshape(self.n, rows).T)
        return out

    def join(
        self, Q: np.ndarray, V: np.ndarray, A: np.ndarray, TAU: np.ndarray, LAM: np.ndarray,
        TA: np.ndarray | None = None,
    ) -> np.ndarray:  # fmt: skip
        """The decision vector of SI arrays, each (rows, N) (TA: the actuator torques, zeros when None)."""
        parts = [Q, V, A / A_SCALE, TAU / self.tau_ref, LAM / self.lam_ref]
        if self.na:
            parts.append((np.zeros((self.na, self.n)) if TA is None else TA) / self.tau_ref)
        return np.concatenate([np.asarray(p, dtype=float).T.ravel() for p in parts])


@dataclass(frozen=True)
class Problem:
    """The NLP and its bounds; :meth:`solver` makes (or reuses) IPOPT's solver of it for one set of options.

    The NLP's graph holds the tree, the mesh's contact pattern and the options; the numbers of one case (the
    model's inertial data, the knots' spacing, the stride, the reference, the trunk's pitch) are its parameters
    ``p`` (:class:`_Parameters`). Two problems with the same :attr:`digest` are therefore one NLP, solved at their
    own ``p``: a solver built for one serves the other, and gives what a solver built afresh would.
    """

    nlp: dict[str, ca.MX]
    p: np.ndarray
    layout: Layout
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    h: np.ndarray
    stride_length: float
    tol: float
    digest: str

    def solver(self, mu_strategy: str, max_iter: int) -> ca.Function:
        """IPOPT on the NLP with the barrier-parameter update ``mu_strategy`` and ``max_iter`` iterations.

        With a :attr:`digest` (``OCPOptions.reuse``) made once per process and thread for each (NLP, options):
        ``nlpsol`` expands the graph and builds the derivatives (most of a case's cost), which no later problem
        of the same digest needs again. Without one, made for this problem."""
        opts: dict[str, bool | int | float | str | dict[str, int | float | str]] = {
            "expand": True,
            "print_time": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": self.tol,
                "constr_viol_tol": self.tol,
                "linear_solver": "mumps",
                "max_iter": max_iter,
                "mu_strategy": mu_strategy,
            },
        }
        if not self.digest:  # an NLP of constants serves this problem alone
            return ca.nlpsol("lepes_ocp", "ipopt", self.nlp, opts)
        key = (self.digest, mu_strategy, max_iter, self.tol)
        cache: dict[tuple[str, str, int, float], ca.Function] = _SOLVERS.__dict__.setdefault("by_key", {})
        if key in cache:
            cache[key] = cache.pop(key)  # now the most recently used
        else:
            while len(cache) >= SOLVER_CACHE:  # the least recently used goes
                cache.pop(next(iter(cache)))
            cache[key] = ca.nlpsol("lepes_ocp", "ipopt", self.nlp, opts)
        return cache[key]


SOLVER_CACHE = 2
"""Solvers kept per thread: a sweep's structures are few (with and without a wearer), and each costs memory
(measured: 60-80 MB at 50 knots, 170 MB at 100)."""
_SOLVERS = threading.local()  # per thread: a solver's stats() are those of its last call


class _Parameters:
    """The NLP's parameter vector, piece by piece: each piece a symbol and this case's value; with
    ``symbolic=False`` each piece is its value, a constant of the graph (and the vector is empty)."""

    def __init__(self, symbolic: bool) -> None:
        self.symbolic = symbolic
        self.symbols: list[ca.MX] = []
        self.values: list[np.ndarray] = []

    def add(self, name: str, value: np.ndarray, rows: int = 1) -> ca.MX | ca.DM:
        """``value`` (given column-major) as a (rows, size / rows) symbol, or as that constant (rows=1: a row)."""
        flat = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
        if not self.symbolic:
            return ca.DM(flat.reshape(-1, rows).T)
        sym = ca.MX.sym(name, flat.size)
        self.symbols.append(sym)
        self.values.append(flat)
        return ca.reshape(sym, rows, flat.size // rows)

    @property
    def symbol(self) -> ca.MX:
        return ca.vertcat(*self.symbols) if self.symbols else ca.MX(0, 1)

    @property
    def value(self) -> np.ndarray:
        return np.concatenate(self.values) if self.values else np.zeros(0)


def _next(X: ca.MX, shift_rows: list[int], shift: float | ca.MX | ca.DM) -> ca.MX:
    """Columns 1..N-1 then column 0 plus ``shift`` on ``shift_rows``: the node after each node."""
    first = X[:, 0]
    if shift_rows:
        add = np.zeros(X.shape[0])
        add[shift_rows] = 1.0
        first = first + shift * ca.DM(add)
    return ca.horzcat(X[:, 1:], first)


def _pick(X: ca.MX, mask: np.ndarray) -> ca.MX:
    """Entries of the (rows, N) X where the (N, rows) mask is true, node-major."""
    idx = np.flatnonzero(np.asarray(mask).ravel())  # vec(X) is column-major: node-major order
    return ca.vec(X)[idx.tolist()]


def build_problem(
    dyn: Dynamics,
    mesh: Mesh,
    stride_time: float,
    stride_length: float,
    reference: np.ndarray,
    bounds_q: tuple[np.ndarray, np.ndarray],
    base_x0: float,
    options: OCPOptions,
    trunk_pitch: np.ndarray | None = None,
) -> Problem:
    """Build the NLP (see the module docstring).

    Args:
        dyn: CasADi dynamics of the model. mesh: The knots and their contact constraints.
        stride_time: T [s]. stride_length: L [m], the base's forward travel per stride.
        reference: (N, 7) tracked pelvis pitch and joint angles [rad] at the knots (CHANNELS order).
        bounds_q: (9,), (9,) joint limits [m, rad] (inf on the base).
        base_x0: base_x at knot 0 [m] (fixes the shift invariance).
        options: Weights, mu, clearance, torque bounds, IPOPT's tolerance.
        trunk_pitch: (3, N) the wearer's prescribed torso pitch in the world [rad] and its rates at the knots
            (``dyn.trunk`` adds its wrench to the base rows); None: the trunk is upright.
    """
    n = mesh.n
    g0 = dyn.bodies.gravity
    mg_value = dyn.total_mass * g0
    assist = options.assist
    lay = Layout(n, mg_value * TAU_REF_ARM, mg_value, 0 if assist is None else len(assist.drives))
    h = mesh.h * stride_time  # [s]
    par = _Parameters(options.reuse)
    model = _Model.of(dyn, par, trunk_pitch is not None)
    mg = model.mg
    reference = np.asarray(reference, dtype=float)
    case = _Case(
        h=par.add("h", h),
        stride_time=par.add("stride_time", np.array(stride_time)),
        stride_length=par.add("stride_length", np.array(stride_length)),
        reference=par.add("reference", reference, rows=reference.shape[1]),
        weights=par.add("weights", mesh.weights),
        pitch=None if trunk_pitch is None else par.add("pitch", np.asarray(trunk_pitch).T, rows=3),
        mg=mg,
        tau_ref=mg * TAU_REF_ARM,
    )
    x = ca.MX.sym("x", lay.size)
    Q, V, A, TAU, LAM = lay.split(x, case.tau_ref, mg)
    TA = lay.split_assist(x, case.tau_ref)
    g: list[ca.MX] = []
    lbg: list[np.ndarray] = []
    ubg: list[np.ndarray] = []

    # name: the family's meaning and unit, for the reader
    def add(expr: ca.MX, lo: float | np.ndarray, hi: float | np.ndarray, name: str) -> None:
        size = expr.shape[0]
        g.append(expr)
        lbg.append(np.broadcast_to(lo, size))
        ubg.append(np.broadcast_to(hi, size))

    eom = model.eom(Q, V, A, TAU, LAM)
    if case.pitch is not None and dyn.trunk is not None:  # the pitching trunk's wrench on the base rows
        bias = dyn.trunk.map(n)(Q[:N_BASE, :], V[:N_BASE, :], A[:N_BASE, :], case.pitch)[0]
        eom = eom + ca.vertcat(bias, ca.MX.zeros(Q.shape[0] - N_BASE, n))
    add(ca.vec(eom), 0.0, 0.0, "equations of motion [N, N m]")
    _collocation(add, model, case, Q, V, A)
    PA = _contacts(add, dyn, mesh, Q, V, A, LAM, options.mu, mg)

    f = _objective(lay, mesh, case, Q, A, TAU, LAM, options, TA)
    if assist is not None:  # the drive trains' rows, and the electrical energy
        from .assist import P_REF_SPEED, add_drive_trains, electrical_power

        assert TA is not None  # the layout has the actuator block with assistance
        add_drive_trains(add, assist, case.weights, V, A, TA)
        if assist.energy > 0:
            f += assist.energy * electrical_power(assist, case.weights, V, A, TA) / (mg * P_REF_SPEED)
    if options.weights.contact_acc > 0:  # the contact points' accelerations at the knots: penalised, not imposed
        f += options.weights.contact_acc * ca.sumsqr(_pick(PA, mesh.vel) / ACC_REF) / n
    lbx, ubx = _bounds(lay, mesh, bounds_q, base_x0, options)
    nlp = {"x": x, "p": par.symbol, "f": f, "g": ca.vertcat(*g)}
    digest = ""  # a graph of constants is this case's alone: not reused
    if options.reuse:  # what the graph holds (the structure), not the parameters' values
        graph = ca.Function("lepes_nlp", [x, par.symbol], [f, nlp["g"]]).serialize()
        digest = hashlib.sha256(graph.encode()).hexdigest()
    return Problem(
        nlp, par.value, lay, lbx, ubx, np.concatenate(lbg), np.concatenate(ubg), h, stride_length, options.tol, digest
    )


@dataclass(frozen=True)
class _Case:
    """The symbols of one case's numbers in the NLP (:class:`_Parameters`).

    h: (1, N) interval lengths [s]. stride_time [s], stride_length [m]. reference: (7, N) [rad]. weights: (1, N)
    the knots' trapezoidal weights (cycle fractions). pitch: (3, N) the torso's world pitch and rates, None:
    upright. mg: the weight [N]. tau_ref: the torque scale [N m]. Symbols, or with ``OCPOptions.reuse`` off the
    values themselves.
    """

    h: ca.MX | ca.DM
    stride_time: ca.MX | ca.DM
    stride_length: ca.MX | ca.DM
    reference: ca.MX | ca.DM
    weights: ca.MX | ca.DM
    pitch: ca.MX | ca.DM | None
    mg: ca.MX | float
    tau_ref: ca.MX | float


@dataclass(frozen=True)
class _Model:
    """The dynamics the NLP calls on its (rows, N) blocks: the model's own Functions (its numbers constants), or
    their parametric twins fed the inertial data as parameters (``OCPOptions.reuse``)."""

    dyn: Dynamics
    parametric: ParametricDynamics | None
    pi: ca.MX | ca.DM | None
    mg: ca.MX | float

    @classmethod
    def of(cls, dyn: Dynamics, par: _Parameters, trunk: bool) -> _Model:
        g0 = dyn.bodies.gravity
        if not par.symbolic:
            return cls(dyn, None, None, dyn.total_mass * g0)
        pdyn = build_parametric(dyn.bodies, dyn.torso if trunk else None)
        values = inertial_vector(dyn.bodies)
        pi = par.add("inertial", values, rows=values.size)
        return cls(dyn, pdyn, pi, pdyn.total_mass(pi) * g0)

    def eom(self, Q: ca.MX, V: ca.MX, A: ca.MX, TAU: ca.MX, LAM: ca.MX) -> ca.MX:
        n = Q.shape[1]
        if self.parametric is None:
            out: ca.MX = self.dyn.eom.map(n)(Q, V, A, TAU, LAM)
        else:
            assert self.pi is not None  # built with the parametric functions
            out = self.parametric.eom.map(n)(Q, V, A, TAU, LAM, ca.repmat(self.pi, 1, n))
        return out

    def com(self, Q: ca.MX, V: ca.MX, A: ca.MX, pitch: ca.MX | ca.DM | None) -> tuple[ca.MX, ca.MX, ca.MX]:
        """The collocated centre of mass and its rates (with the torso at ``pitch``; None: upright)."""
        n = Q.shape[1]
        pis = [] if self.pi is None else [ca.repmat(self.pi, 1, n)]
        funcs = (self.dyn.trunk_com, self.dyn.com_motion) if self.parametric is None else (
            self.parametric.trunk_com, self.parametric.com_motion)  # fmt: skip
        if pitch is not None and funcs[0] is not None:
            C, Cd, Cdd = funcs[0].map(n)(Q, V, A, pitch, *pis)
        else:
            C, Cd, Cdd = funcs[1].map(n)(Q, V, A, *pis)
        return C, Cd, Cdd


def _collocation(add: AddRows, model: _Model, case: _Case, Q: ca.MX, V: ca.MX, A: ca.MX) -> None:
    """The cubic-spline rows of (c_x, c_z, base_pitch, joints) with the stride's wrap (module docstring).

    With a pitching trunk c is the centre of mass with the torso at its prescribed pitch (``dyn.trunk_com``),
    so that the discrete momentum balance stays exact."""
    C, Cd, Cdd = model.com(Q, V, A, case.pitch)
    # Translation: the centre of mass is collocated (see the module docstring); rotations: q itself.
    Y, Yd, Ydd = ca.vertcat(C, Q[2:, :]), ca.vertcat(Cd, V[2:, :]), ca.vertcat(Cdd, A[2:, :])
    Yn, Ydn, Yddn = _next(Y, [0], case.stride_length), _next(Yd, [], 0.0), _next(Ydd, [], 0.0)
    H = ca.repmat(case.h, Y.shape[0], 1)
    add(ca.vec(Yn - Y - H * Yd - H**2 * (2.0 * Ydd + Yddn) / 6.0), 0.0, 0.0, "collocation q [m, rad]")
    add(ca.vec(Ydn - Yd - 0.5 * H * (Ydd + Yddn)), 0.0, 0.0, "collocation v [m/s, rad/s]")


def _contacts(
    add: AddRows, dyn: Dynamics, mesh: Mesh, Q: ca.MX, V: ca.MX, A: ca.MX, LAM: ca.MX, mu: float, mg: ca.MX | float
) -> ca.MX:
    """Touch-down heights, contact velocities, swing clearance and friction cones; returns the points'
    accelerations (8, N) for the objective's penalty (the points' functions hold geometry only)."""
    n = mesh.n
    P, PV = dyn.points.map(n)(Q, V)
    z_of = np.zeros((n, NL), dtype=bool)
    z_of[:, 1::2] = mesh.start_z
    add(_pick(P, z_of), 0.0, 0.0, "touch-down height [m]")
    add(_pick(PV, mesh.vel), 0.0, 0.0, "contact velocity [m/s]")
    free = np.zeros((n, NL), dtype=bool)
    free[:, 1::2] = ~mesh.active
    add(_pick(P, free), _lowest(mesh), np.inf, "clearance [m]")
    x_of, z_of = np.zeros((n, NL), dtype=bool), np.zeros((n, NL), dtype=bool)
    x_of[:, 0::2] = z_of[:, 1::2] = mesh.loaded
    fx, fz = _pick(LAM, x_of), _pick(LAM, z_of)
    add(ca.vertcat(fx - mu * fz, -fx - mu * fz) / mg, -np.inf, 0.0, "friction cone [BW]")
    return dyn.point_acc.map(n)(Q, V, A)


def _lowest(mesh: Mesh) -> np.ndarray:
    """Lower bounds of the free points' heights, in the order :func:`_pick` takes them."""
    return mesh.lowest.ravel()[np.flatnonzero(~mesh.active.ravel())]


def _objective(
    lay: Layout, mesh: Mesh, case: _Case, Q: ca.MX, A: ca.MX, TAU: ca.MX, LAM: ca.MX, options: OCPOptions,
    TA: ca.MX | None = None,
) -> ca.MX:  # fmt: skip
    """Time means over the stride (trapezoidal weights; the rates' squares integrated exactly).

    With the actuator torques TA (designed assistance) the effort term is the wearer's, ``tau - tau_a`` at the
    motored joints (:mod:`lepes_dyn.gait.optimal.assist`), and tau_a's rate penalised when asked."""
    w = options.weights
    err = Q[2:, :] - case.reference
    tau_s, lam_s = TAU / case.tau_ref, LAM / case.mg
    effort = tau_s
    rates = [(w.smooth_a, A / A_REF), (w.smooth_tau, tau_s), (w.smooth_lam, lam_s)]
    if TA is not None:
        from .assist import wearer_torque

        effort = wearer_torque(TAU, TA) / case.tau_ref
        assert options.assist is not None  # TA is built only with designed assistance
        if options.assist.smooth_actuator > 0:
            rates.append((options.assist.smooth_actuator, TA / case.tau_ref))
    per_knot = w.pelvis * err[0, :] ** 2 + w.joints * ca.sum1(err[1:, :] ** 2)
    per_knot += w.tau * ca.sum1(effort**2) + w.lam * ca.sum1(lam_s**2)
    f = ca.dot(case.weights, per_knot)
    inv_h = 1.0 / case.h
    for weight, X in rates:
        d = ca.horzcat(X[:, 1:], X[:, 0]) - X  # the wrap: knot N is knot 0 (rates are periodic)
        f += weight * SMOOTH_TIME**2 * ca.dot(inv_h, ca.sum1(d**2)) / case.stride_time
    return f


def _bounds(
    lay: Layout, mesh: Mesh, bounds_q: tuple[np.ndarray, np.ndarray], base_x0: float, options: OCPOptions
) -> tuple[np.ndarray, np.ndarray]:
    n = lay.n
    big = np.inf
    lo_q = np.tile(np.asarray(bounds_q[0], dtype=float)[:, None], (1, n))
    hi_q = np.tile(np.asarray(bounds_q[1], dtype=float)[:, None], (1, n))
    lo_q[0, 0] = hi_q[0, 0] = base_x0
    free = np.full((NQ, n), big)
    tmax = np.array([big if m is None else m for m in options.max_torque])
    lo_t, hi_t = np.tile(-tmax[:, None], (1, n)), np.tile(tmax[:, None], (1, n))
    lo_l, hi_l = np.zeros((NL, n)), np.zeros((NL, n))
    act = mesh.loaded.T  # (4, N)
    lo_l[0::2][act], hi_l[0::2][act] = -big, big
    hi_l[1::2][act] = big
    ta = np.full((lay.na, n), big)  # the actuator torques: bounded by their drive-train rows, not here
    lbx = lay.join(lo_q, -free, -free, lo_t, lo_l, -ta)
    ubx = lay.join(hi_q, free, free, hi_t, hi_l, ta)
    return lbx, ubx
