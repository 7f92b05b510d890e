"""Planar dynamics of the model as CasADi SX expressions, read from the Pinocchio model.

The optimiser needs exact derivatives, so the equations of motion are written once in CasADi
from the same ``pin.Model`` that ``lepes id`` uses (masses, centres of mass, rotational inertia
about y, joint placements, axis signs, armature), and tests/test_ocp_dynamics.py checks them
against ``pin.rnea``, ``pin.crba``, frame Jacobians and frame positions on random states.

Planar RNEA (x-z plane, rotations about +y; a vector (x, z) fixed in a body of world pitch
theta is ``R(theta) (x, z) = (c x + s z, -s x + c z)`` in world axes):

- forward: body j of parent p: origin ``o_j = o_p + R(theta_p) offset_j``, pitch
  ``theta_j = theta_p + pitch0_j + sign_j q_j``, ``omega_j = omega_p + sign_j v_j``,
  ``alpha_j = alpha_p + sign_j a_j``; origin acceleration
  ``a_j = a_p + alpha_p x r - omega_p^2 r`` with ``r = o_j - o_p`` and ``w x (rx, rz) = (w rz, -w rx)``;
  gravity enters as a base acceleration of +g (the usual RNEA trick);
- per body: ``f = m a_c`` at its centre of mass c, ``n = I_yy alpha`` about c (the gyroscopic
  term has no y component for a rotation about y, so I_xy and I_yz play no part);
- backward: force and moment about each joint origin summed from the leaves
  (``(r x F)_y = r_z F_x - r_x F_z``); the generalized force of joint j is ``sign_j N_j`` plus
  its armature times a_j; the base rows are the base body's total force (x, z) and moment
  about its origin, the generalized forces of Pinocchio's (PX, PZ, RY) composite.

Contact points are the frames the contacts module uses (``<s>_heel`` and ``<s>_toe``), their
positions built on the same chain; Jacobians and drifts come from CasADi's exact derivatives.
A point force lambda_p = (Fx, Fz) [N] (ground on foot, world axes) adds ``J_p^T lambda_p``.

With a wearer's torso (``build_dynamics(model, torso)``) the trunk has a prescribed world pitch
(a parameter of each node, not a variable; q_lumbar is that pitch less the base's):
``trunk`` gives the wrench its motion adds to the base rows and tau_lumbar, the same expressions
as :mod:`lepes_dyn.dynamics.trunk` (one function for numpy and CasADi, so the OCP and ``lepes id``
agree by construction).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ...core.conventions import SIDES
from ...dynamics.trunk import torso_motion, wrench_terms
from ...model.kinematics_batch import PlanarChain, planar_chain
from ...model.trunk import Torso

POINTS = tuple(f"{s}_{p}" for s in SIDES for p in ("heel", "toe"))
"""Contact points, in the order of the force vector lambda (Fx, Fz per point)."""
N_BASE = 3


def _rot(th: ca.SX, x: float | ca.SX, z: float | ca.SX) -> tuple[ca.SX, ca.SX]:
    c, s = ca.cos(th), ca.sin(th)
    return c * x + s * z, -s * x + c * z


def _cross_w(w: ca.SX, rx: ca.SX, rz: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(0, w, 0) x (rx, 0, rz) in the x-z plane."""
    return w * rz, -w * rx


def _moment(rx: ca.SX, rz: ca.SX, fx: ca.SX, fz: ca.SX) -> ca.SX:
    """y component of (rx, 0, rz) x (fx, 0, fz)."""
    return rz * fx - rx * fz


@dataclass(frozen=True)
class PlanarBodies:
    """The inertial data of the planar tree, read from a Pinocchio model.

    Attributes:
        chain: Joint tree (parents, placements, axis signs, v indices).
        mass: Per joint id, body mass [kg]. com: Per joint id, centre of mass (x, z) in the joint frame [m].
        inertia_yy: Per joint id, rotational inertia about y through the centre of mass [kg m^2].
        armature: (nv,) rotor armature [kg m^2]. gravity: g along -z [m/s^2].
    """

    chain: PlanarChain
    mass: np.ndarray
    com: np.ndarray
    inertia_yy: np.ndarray
    armature: np.ndarray
    gravity: float

    @classmethod
    def of(cls, model: pin.Model) -> PlanarBodies:
        """Read a planar-rooted model (see :func:`lepes_dyn.model.kinematics_batch.planar_chain`)."""
        chain = planar_chain(model)
        g = np.asarray(model.gravity.linear)
        if abs(g[0]) > 0 or abs(g[1]) > 0:
            raise ValueError(f"gravity {g.tolist()} is not along z")
        n = model.njoints
        mass, com, iyy = np.zeros(n), np.zeros((n, 2)), np.zeros(n)
        for j in range(1, n):
            inertia = model.inertias[j]
            mass[j] = inertia.mass
            com[j] = np.asarray(inertia.lever)[[0, 2]]
            iyy[j] = np.asarray(inertia.inertia)[1, 1]
        return cls(chain, mass, com, iyy, np.array(model.armature, dtype=float), float(-g[2]))


_QVA = ("q", "v", "a")
_PerJoint = dict[int, ca.SX]
"""One expression per joint id."""


def _forward(
    b: PlanarBodies, q: ca.SX, a: ca.SX | None, v: ca.SX | None
) -> tuple[_PerJoint, _PerJoint, _PerJoint, _PerJoint, _PerJoint, _PerJoint, _PerJoint]:
    """Per joint id: pitch, origin (x, z), and with v, a: omega, alpha, origin acceleration (gravity included).

    v and a come together (both or neither)."""
    ch = b.chain
    th, ox, oz = {1: q[2]}, {1: q[0]}, {1: q[1]}
    w: _PerJoint = {}
    al: _PerJoint = {}
    ax: _PerJoint = {}
    az: _PerJoint = {}
    if v is not None:
        assert a is not None  # given with v
        w[1], al[1], ax[1], az[1] = v[2], a[2], a[0], a[1] + b.gravity
    for j in range(2, len(ch.parent)):
        p = ch.parent[j]
        rx, rz = _rot(th[p], *ch.offset[j])
        ox[j], oz[j] = ox[p] + rx, oz[p] + rz
        th[j] = th[p] + ch.pitch0[j] + ch.sign[j] * q[ch.vidx[j]]
        if v is not None:
            assert a is not None  # given with v
            cx, cz = _cross_w(al[p], rx, rz)
            ax[j] = ax[p] + cx - w[p] ** 2 * rx
            az[j] = az[p] + cz - w[p] ** 2 * rz
            w[j] = w[p] + ch.sign[j] * v[ch.vidx[j]]
            al[j] = al[p] + ch.sign[j] * a[ch.vidx[j]]
    return th, ox, oz, w, al, ax, az


@dataclass(frozen=True)
class Inertial:
    """The numbers the equations of motion multiply by, per joint id: floats, or CasADi symbols for an NLP built
    once and solved for many models of one tree (:func:`build_parametric`).

    Attributes:
        mass, com_x, com_z, inertia_yy: Per joint id (index 0, the universe, unused) [kg, m, m, kg m^2].
        armature: (nv,) [kg m^2]. total: The model's mass [kg].
    """

    mass: list[Any]
    com_x: list[Any]
    com_z: list[Any]
    inertia_yy: list[Any]
    armature: Any
    total: Any

    @classmethod
    def of(cls, b: PlanarBodies) -> Inertial:
        """The model's own numbers (the expressions :func:`build_dynamics` bakes in)."""
        mass = [float(m) for m in b.mass]
        com = [tuple(float(c) for c in row) for row in b.com]
        return cls(
            mass, [c[0] for c in com], [c[1] for c in com], [float(i) for i in b.inertia_yy], ca.DM(b.armature),
            float(np.sum(b.mass)),
        )  # fmt: skip

    @classmethod
    def symbolic(cls, b: PlanarBodies) -> tuple[Inertial, ca.SX]:
        """Symbols in the layout of :func:`inertial_vector`, and their vector."""
        n, nv = len(b.mass), b.chain.nv
        pi = ca.SX.sym("inertial", 4 * n + nv)
        part = [[pi[k * n + j] for j in range(n)] for k in range(4)]
        arm = pi[4 * n :]
        return cls(part[0], part[1], part[2], part[3], arm, ca.sum1(pi[1:n])), pi


def inertial_vector(b: PlanarBodies) -> np.ndarray:
    """The values of :meth:`Inertial.symbolic`'s vector: mass, com x, com z, I_yy per joint id, then the armature."""
    return np.concatenate([b.mass, b.com[:, 0], b.com[:, 1], b.inertia_yy, b.armature])


def rnea_expr(b: PlanarBodies, q: ca.SX, v: ca.SX, a: ca.SX, inertial: Inertial | None = None) -> ca.SX:
    """Generalized forces M a + h (nv,) [N, N, N m, N m ...] (armature included); ``inertial``: the numbers to
    multiply by (None: the model's)."""
    ch = b.chain
    n = len(ch.parent)
    k = Inertial.of(b) if inertial is None else inertial
    th, ox, oz, w, al, ax, az = _forward(b, q, a, v)
    fx, fz, mom = {}, {}, {}
    for j in range(n - 1, 0, -1):
        rcx, rcz = _rot(th[j], k.com_x[j], k.com_z[j])
        cx, cz = _cross_w(al[j], rcx, rcz)
        acx = ax[j] + cx - w[j] ** 2 * rcx
        acz = az[j] + cz - w[j] ** 2 * rcz
        fx[j], fz[j] = k.mass[j] * acx, k.mass[j] * acz
        mom[j] = k.inertia_yy[j] * al[j] + _moment(rcx, rcz, fx[j], fz[j])
        for c in (i for i in range(j + 1, n) if ch.parent[i] == j):
            fx[j] += fx[c]
            fz[j] += fz[c]
            mom[j] += mom[c] + _moment(ox[c] - ox[j], oz[c] - oz[j], fx[c], fz[c])
    out = [fx[1], fz[1], mom[1]] + [None] * (ch.nv - N_BASE)
    for j in range(2, n):
        out[ch.vidx[j]] = ch.sign[j] * mom[j]
    gen = ca.vertcat(*out)
    with_armature: ca.SX = gen + k.armature * a
    return with_armature


def point_expr(b: PlanarBodies, q: ca.SX, frames: tuple[str, ...] = POINTS) -> ca.SX:
    """World (x, z) of each frame, stacked (2 len(frames),) [m]."""
    th, ox, oz, *_ = _forward(b, q, None, None)
    out = []
    for name in frames:
        joint, t, _ = b.chain.frames[name]
        rx, rz = _rot(th[joint], *t)
        out += [ox[joint] + rx, oz[joint] + rz]
    return ca.vertcat(*out)


def com_expr(b: PlanarBodies, q: ca.SX, inertial: Inertial | None = None) -> ca.SX:
    """Centre of mass (x, z) of the whole model [m]; ``inertial`` as :func:`rnea_expr`'s."""
    k = Inertial.of(b) if inertial is None else inertial
    th, ox, oz, *_ = _forward(b, q, None, None)
    mx = mz = ca.SX(0.0)  # the same expressions as from 0.0: CasADi drops the zero term
    for j in range(1, len(b.chain.parent)):
        rx, rz = _rot(th[j], k.com_x[j], k.com_z[j])
        mx += k.mass[j] * (ox[j] + rx)
        mz += k.mass[j] * (oz[j] + rz)
    com: ca.SX = ca.vertcat(mx / k.total, mz / k.total)
    return com


@dataclass(frozen=True)
class Dynamics:
    """CasADi Functions of the planar model (each on one sample; ``.map(N)`` for N).

    Attributes:
        bodies: The inertial data they were built from.
        rnea: (q, v, a) -> M a + h (nv,).
        inverse: (q, v, a, lam) -> M a + h - J^T lam (nv,): its joint rows are the torques, its base
            rows the wrench left on the base [N, N, N m].
        eom: (q, v, a, tau, lam) -> M a + h - S^T tau - J^T lam (nv,), zero on a dynamically consistent sample.
        points: (q, v) -> (positions (2 P,) [m], velocities (2 P,) [m/s]) of :data:`POINTS`.
        jacobian: q -> (2 P, nv) point Jacobian, rows (x, z) per point.
        drift: (q, v) -> (2 P,) classical point acceleration at a = 0 [m/s^2].
        point_acc: (q, v, a) -> (2 P,) classical point acceleration ``J a + drift`` [m/s^2].
        mass_matrix: q -> (nv, nv) M (armature on the diagonal).
        com: q -> centre of mass (x, z) [m].
        com_motion: (q, v, a) -> centre of mass position [m], velocity [m/s], acceleration [m/s^2] (x, z each).
        total_mass: [kg].
        trunk: (q, v, a of the base (3 each), pitch (3: the torso's world pitch [rad], rate, acceleration)) ->
            (base bias (3,) relative to the model's rigid upright torso [N, N, N m], tau_lumbar [N m]);
            None without a torso.
        trunk_com: (q, v, a, pitch) -> the centre of mass of the model *with the torso pitched*: position [m],
            velocity [m/s], acceleration [m/s^2] (x, z each); the collocated quantity with a trunk. None without.
        torso: The torso they were built with (None: none).
    """

    bodies: PlanarBodies
    rnea: ca.Function
    inverse: ca.Function
    eom: ca.Function
    points: ca.Function
    jacobian: ca.Function
    drift: ca.Function
    point_acc: ca.Function
    mass_matrix: ca.Function
    com: ca.Function
    com_motion: ca.Function
    total_mass: float
    trunk: ca.Function | None = None
    trunk_com: ca.Function | None = None
    torso: Torso | None = None

    @property
    def nv(self) -> int:
        return self.bodies.chain.nv


def trunk_function(torso: Torso, gravity: float) -> ca.Function:
    """(q, v, a, pitch) -> (base bias (3,), tau_lumbar): the prescribed trunk (see :attr:`Dynamics.trunk`)."""
    q, v, a = ca.SX.sym("q", N_BASE), ca.SX.sym("v", N_BASE), ca.SX.sym("a", N_BASE)
    phi = ca.SX.sym("pitch", 3)
    base = tuple(tuple(x[k] for k in range(N_BASE)) for x in (q, v, a))
    lumbar = (phi[0] - q[2], phi[1] - v[2], phi[2] - a[2])
    *pitched, tau = wrench_terms(torso, base, lumbar, gravity, ca.cos, ca.sin)
    *rigid, _ = wrench_terms(torso, base, (0.0, 0.0, 0.0), gravity, ca.cos, ca.sin)
    bias = ca.vertcat(*(p - r for p, r in zip(pitched, rigid, strict=True)))
    return ca.Function("trunk", [q, v, a, phi], [bias, tau], ["q", "v", "a", "pitch"], ["bias", "tau_lumbar"])


def trunk_com_function(torso: Torso, b: PlanarBodies, inertial: tuple[Inertial, ca.SX] | None = None) -> ca.Function:
    """(q, v, a, pitch) -> (c, cd, cdd) of the whole model with the torso at its prescribed pitch.

    The model's rigid centre of mass moved by the torso's share: ``c + (m_t / M) (p_C - p_C,upright)``,
    and likewise for the rates (:func:`lepes_dyn.dynamics.trunk.torso_motion` for p_C and its rates).
    ``inertial``: symbols and their vector (:meth:`Inertial.symbolic`), an input after the pitch; None: the model's.
    """
    nv = b.chain.nv
    q, v, a = ca.SX.sym("q", nv), ca.SX.sym("v", nv), ca.SX.sym("a", nv)
    phi = ca.SX.sym("pitch", 3)
    k = Inertial.of(b) if inertial is None else inertial[0]
    c = com_expr(b, q, k)
    Jc = ca.jacobian(c, q)
    cd = Jc @ v
    cdd = Jc @ a + ca.jtimes(cd, q, v)
    base = tuple(tuple(x[k] for k in range(N_BASE)) for x in (q, v, a))
    pitched = torso_motion(torso, base, (phi[0] - q[2], phi[1] - v[2], phi[2] - a[2]), ca.cos, ca.sin)
    rigid = torso_motion(torso, base, (0.0, 0.0, 0.0), ca.cos, ca.sin)
    share = torso.mass / k.total

    def moved(key: str) -> ca.SX:
        shift: ca.SX = ca.vertcat(*(share * (p - r) for p, r in zip(pitched[key], rigid[key], strict=True)))
        return shift

    out = [c + moved("p"), cd + moved("v"), cdd + moved("a")]
    if inertial is not None:
        return ca.Function("trunk_com", [q, v, a, phi, inertial[1]], out, [*_QVA, "pitch", "pi"], ["c", "cd", "cdd"])
    return ca.Function("trunk_com", [q, v, a, phi], out, [*_QVA, "pitch"], ["c", "cd", "cdd"])


def build_dynamics(model: pin.Model, torso: Torso | None = None) -> Dynamics:
    """The CasADi Functions of a planar-rooted Pinocchio model (see the module docstring); ``torso``: the
    wearer's pitching trunk (:class:`lepes_dyn.model.trunk.Torso`), None: upright."""
    b = PlanarBodies.of(model)
    nv = b.chain.nv
    q, v, a = ca.SX.sym("q", nv), ca.SX.sym("v", nv), ca.SX.sym("a", nv)
    tau = ca.SX.sym("tau", nv - N_BASE)
    lam = ca.SX.sym("lam", 2 * len(POINTS))
    gen = rnea_expr(b, q, v, a)
    p = point_expr(b, q)
    J = ca.jacobian(p, q)
    pv = J @ v
    drift = ca.jtimes(pv, q, v)
    inv = gen - J.T @ lam
    eom = inv - ca.vertcat(ca.DM.zeros(N_BASE), tau)
    M = ca.jacobian(gen, a)
    c = com_expr(b, q)
    Jc = ca.jacobian(c, q)

    cd = Jc @ v
    cdd = Jc @ a + ca.jtimes(cd, q, v)
    return Dynamics(
        bodies=b,
        rnea=ca.Function("rnea", [q, v, a], [gen], ["q", "v", "a"], ["gen"]),
        inverse=ca.Function("inverse", [q, v, a, lam], [inv], ["q", "v", "a", "lam"], ["gen"]),
        eom=ca.Function("eom", [q, v, a, tau, lam], [eom], ["q", "v", "a", "tau", "lam"], ["res"]),
        points=ca.Function("points", [q, v], [p, pv], ["q", "v"], ["pos", "vel"]),
        jacobian=ca.Function("jacobian", [q], [J], ["q"], ["J"]),
        drift=ca.Function("drift", [q, v], [drift], ["q", "v"], ["drift"]),
        point_acc=ca.Function("point_acc", [q, v, a], [J @ a + drift], ["q", "v", "a"], ["acc"]),
        mass_matrix=ca.Function("mass_matrix", [q], [M], ["q"], ["M"]),
        com=ca.Function("com", [q], [c], ["q"], ["com"]),
        com_motion=ca.Function("com_motion", [q, v, a], [c, cd, cdd], ["q", "v", "a"], ["c", "cd", "cdd"]),
        total_mass=float(np.sum(b.mass)),
        trunk=None if torso is None else trunk_function(torso, b.gravity),
        trunk_com=None if torso is None else trunk_com_function(torso, b),
        torso=torso,
    )


@dataclass(frozen=True)
class ParametricDynamics:
    """The Functions an NLP needs, with the model's inertial numbers as their last input ``pi``
    (:func:`inertial_vector`), so that one NLP serves every model of the same tree (payloads, wearer masses).

    Attributes:
        eom: (q, v, a, tau, lam, pi) -> as :attr:`Dynamics.eom`. com_motion: (q, v, a, pi) -> as
            :attr:`Dynamics.com_motion`. trunk_com: (q, v, a, pitch, pi) -> as :attr:`Dynamics.trunk_com`; None
            without a torso. total_mass: pi -> the model's mass [kg]. pi_size: The length of pi.
    """

    eom: ca.Function
    com_motion: ca.Function
    trunk_com: ca.Function | None
    total_mass: ca.Function
    pi_size: int


def build_parametric(b: PlanarBodies, torso: Torso | None = None) -> ParametricDynamics:
    """:class:`ParametricDynamics` of a planar tree (:attr:`Dynamics.bodies`): its placements and axes fixed, its
    masses, centres of mass, inertias and armature symbols; the torso's numbers (the wearer's) stay fixed."""
    k, pi = Inertial.symbolic(b)
    nv = b.chain.nv
    q, v, a = ca.SX.sym("q", nv), ca.SX.sym("v", nv), ca.SX.sym("a", nv)
    tau = ca.SX.sym("tau", nv - N_BASE)
    lam = ca.SX.sym("lam", 2 * len(POINTS))
    J = ca.jacobian(point_expr(b, q), q)
    eom = rnea_expr(b, q, v, a, k) - J.T @ lam - ca.vertcat(ca.DM.zeros(N_BASE), tau)
    c = com_expr(b, q, k)
    Jc = ca.jacobian(c, q)
    cd = Jc @ v
    cdd = Jc @ a + ca.jtimes(cd, q, v)
    return ParametricDynamics(
        eom=ca.Function("eom", [q, v, a, tau, lam, pi], [eom], [*_QVA, "tau", "lam", "pi"], ["res"]),
        com_motion=ca.Function("com_motion", [q, v, a, pi], [c, cd, cdd], [*_QVA, "pi"], ["c", "cd", "cdd"]),
        trunk_com=None if torso is None else trunk_com_function(torso, b, (k, pi)),
        total_mass=ca.Function("total_mass", [pi], [k.total], ["pi"], ["mass"]),
        pi_size=int(pi.shape[0]),
    )
