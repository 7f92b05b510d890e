"""Designed assistance in the tracking OCP: each motored joint's torque split between its actuator and the wearer.

With :class:`AssistOCP` in :attr:`~lepes_dyn.gait.optimal.options.OCPOptions.assist`, the problem gets one more
unknown per motored joint (hips, knees; the ankles stay the wearer's) and knot: the actuator's joint-side torque
tau_a (the torque the drive delivers to the joint, reflected rotor inertia included, as ``actuator_tau_<joint>``
of ``lepes id``). The wearer's muscles supply ``tau_w = tau - tau_a``, tau the joint torque of the equations of
motion (whose mass matrix holds the model's armature N^2 J_r).

The drive train at every knot, with the formulas of :mod:`lepes_dyn.dynamics.motors` (gear ratio N, efficiency
eta, rotor inertia J_r, torque constant k_t = k_e in SI):

- ``tau_load = tau_a - N^2 J_r qdd``; motor torque ``tau_m = J_r N qdd + tau_load / (N eta)`` when motoring
  (``tau_load qd >= 0``), ``J_r N qdd + tau_load eta / N`` when generating; current ``i = tau_m / k_t``;
- peak current ``|i| <= i_peak`` and the voltage line ``|k_e N qd + R i| <= v_max`` are imposed on *both*
  branches' values (and the voltage at both R_cold and R_hot): the exact motor torque is one of the two and
  the voltage is convex in R, so the exact formula meets them whatever the branch and winding temperature,
  with no smoothing error;
- max speed ``|N qd| <= speed_max``: a constraint on the motion itself (the rotor turns with the joint,
  whatever its torque); reported when it binds;
- RMS motor torque over the cycle ``<= tau_cont`` (the thermal limit as a cycle constraint), on the
  trapezoidal weights of the mesh, backed off by :data:`RMS_BACKOFF`, with the branch *smoothed*:
  ``tau_m ~ J_r N qdd + (tau_load / N) (c0 + c1 tanh(tau_load qd / p_smooth))`` with ``c0 = (1/eta + eta)/2``,
  ``c1 = (1/eta - eta)/2`` (exact
  beyond a few p_smooth of load power; halfway between the branches at zero power). The exact RMS is checked
  afterwards (``lepes size``'s own checks on the output CSV).
- The winding temperature is not constrained: its periodic two-node model is an ODE over many strides
  (time constants of tens of seconds against a 1.2 s stride), so over a cycle it is set by the RMS current,
  which the continuous-torque row bounds; ``lepes size`` checks the temperature on the output.

The objective replaces the gait's effort on tau by the wearer's effort ``mean (tau_w / tau_ref)^2`` summed over
the six joints (tau_w = tau at the ankles), tau_ref = M g 0.1 m as in the gait's effort term (about 1 N m/kg):
a sum of squared joint moments is the usual proxy of muscle effort when the muscles are not modelled (squared
activations of muscles of similar strength scale with the squared moment they make); normalised by the body
weight it is dimensionless and the weight does not change with the wearer. Plus ``energy`` times the mean
electrical power ``sum (tau_m N qd + R_hot i^2)`` (smoothed tau_m) over P_ref = M g 1 m/s, plus optionally
(``smooth_actuator``, 0 by default) the squared rate of tau_a like the gait's tau rate term. By default it is
off: the total torque's rate is already penalised, and with it on an unbounded actuator no longer takes the
whole torque (measured at 30 nodes with the gait's 1e-3: the wearer kept 4-6 % of the unassisted RMS).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from ...core.conventions import JOINTS, MOTORED_JOINTS
from ...core.errors import ParameterError

AddRows = Callable[[ca.MX, "float | np.ndarray", "float | np.ndarray", str], None]
"""``add(expr, lo, hi, name)`` of :func:`lepes_dyn.gait.optimal.problem.build_problem`: constraint rows with their
bounds (scalars or one per row); defined here, below the problem, which imports this module's rows."""

_E = TypeVar("_E", ca.MX, np.ndarray)  # the drive-train formulas are elementwise on CasADi or numpy arrays

P_SMOOTH = 1.0  # [W] load-power scale of the smoothed motoring/generating branch
P_REF_SPEED = 1.0  # [m/s] P_ref = M g P_REF_SPEED: the electrical-power normalisation
ENERGY_WEIGHT = 1e-2  # default weight of the mean electrical power / P_ref
RMS_BACKOFF = 0.01
"""The RMS row holds the smoothed motor torque's RMS to (1 - RMS_BACKOFF) of the continuous torque, so that the
exact formula's RMS (checked afterwards) stays within it: without it, the exact RMS came out 0.1-0.5 % over
(75 kg wearer, model motors, 30 nodes)."""


@dataclass(frozen=True)
class DriveTrain:
    """One motored joint's drive train (a motor through a gearbox), SI units.

    Attributes:
        joint: One of MOTORED_JOINTS. ratio: N [-]. efficiency: eta in (0, 1]. j_rotor: J_r (+ gear input) [kg m^2].
        k_t: Torque constant = back-EMF constant [N m/A = V s/rad].
        r_cold, r_hot: Terminal resistance at ambient and at the max winding temperature [ohm].
        i_peak: Peak current [A] (None: unbounded). v_max: Supply x duty [V] (None: unbounded).
        speed_max: Max motor speed [rad/s] (None: unbounded). tau_cont: Continuous (RMS) motor torque [N m]
            (None: unbounded).
    """

    joint: str
    ratio: float
    efficiency: float
    j_rotor: float
    k_t: float
    r_cold: float
    r_hot: float
    i_peak: float | None = None
    v_max: float | None = None
    speed_max: float | None = None
    tau_cont: float | None = None

    def __post_init__(self) -> None:
        if self.joint not in MOTORED_JOINTS:
            raise ParameterError("joint", f"drive train on {self.joint!r}: expected one of {MOTORED_JOINTS}")
        for name in ("ratio", "k_t"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ParameterError(name, f"{self.joint} {name}={getattr(self, name)!r}: expected a number > 0")
        if not (0 < self.efficiency <= 1):
            raise ParameterError("efficiency", f"{self.joint} efficiency={self.efficiency!r}: expected (0, 1]")
        for name in ("j_rotor", "r_cold", "r_hot"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ParameterError(name, f"{self.joint} {name}={getattr(self, name)!r}: expected a number >= 0")
        for name in ("i_peak", "v_max", "speed_max", "tau_cont"):
            value = getattr(self, name)
            if value is not None and not (value >= 0 and not np.isnan(value)):
                raise ParameterError(name, f"{self.joint} {name}={value!r}: expected a number >= 0 or None")


@dataclass(frozen=True)
class AssistOCP:
    """The designed assistance: the four drive trains and the objective's settings (module docstring).

    Attributes:
        drives: One :class:`DriveTrain` per motored joint, in MOTORED_JOINTS order.
        energy: Weight of the mean electrical power over M g 1 m/s (>= 0; 0: the wearer's effort alone).
        p_smooth: Load-power scale of the smoothed branch in the RMS and energy terms [W].
        smooth_actuator: Weight of tau_a's squared rate (as ``Weights.smooth_tau``; >= 0, 0: none).
    """

    drives: tuple[DriveTrain, ...]
    energy: float = ENERGY_WEIGHT
    p_smooth: float = P_SMOOTH
    smooth_actuator: float = 0.0

    def __post_init__(self) -> None:
        if tuple(d.joint for d in self.drives) != MOTORED_JOINTS:
            raise ParameterError("drives", f"assist drives: expected one per joint of {MOTORED_JOINTS}, in order")
        if not (np.isfinite(self.energy) and self.energy >= 0):
            raise ParameterError("energy", f"assist energy weight {self.energy!r}: expected a number >= 0")
        if not (np.isfinite(self.smooth_actuator) and self.smooth_actuator >= 0):
            raise ParameterError("smooth_actuator", f"assist smooth_actuator {self.smooth_actuator!r}: expected >= 0")
        if not (np.isfinite(self.p_smooth) and self.p_smooth > 0):
            raise ParameterError("p_smooth", f"assist p_smooth {self.p_smooth!r}: expected a number > 0")


JOINT_INDEX = tuple(JOINTS.index(j) for j in MOTORED_JOINTS)
"""Each motored joint's column in JOINTS order (tau rows of the OCP)."""


def motor_branches(d: DriveTrain, ta: _E, qd: _E, qdd: _E) -> tuple[_E, _E, _E]:
    """(tau_m motoring, tau_m generating, tau_load) of the drive ``d`` (CasADi or numpy, elementwise)."""
    n, eta, j = d.ratio, d.efficiency, d.j_rotor
    tl = ta - n**2 * j * qdd
    return j * n * qdd + tl / (n * eta), j * n * qdd + tl * eta / n, tl


def motor_smooth(d: DriveTrain, ta: _E, qd: _E, qdd: _E, p_smooth: float, tanh: Callable[[Any], Any] = ca.tanh) -> _E:
    """The smoothed motor torque (module docstring) [N m]; ``tanh``: ca.tanh (CasADi) or np.tanh (numpy)."""
    n, eta, j = d.ratio, d.efficiency, d.j_rotor
    tl = ta - n**2 * j * qdd
    c0, c1 = 0.5 * (1.0 / eta + eta), 0.5 * (1.0 / eta - eta)
    tau_m: _E = j * n * qdd + tl / n * (c0 + c1 * tanh(tl * qd / p_smooth))
    return tau_m


def add_drive_trains(add: AddRows, assist: AssistOCP, weights: ca.MX | ca.DM, V: ca.MX, A: ca.MX, TA: ca.MX) -> None:
    """The drive-train rows at every knot and the RMS row over the cycle (module docstring).

    Args:
        add: ``add(expr, lo, hi, name)`` of :func:`lepes_dyn.gait.optimal.problem.build_problem`.
        weights: (1, N) trapezoidal weights of the knots (cycle fractions, sum 1; the NLP's parameters). V, A: (9, N).
            TA: (4, N) [N m].
    """
    w = weights
    for row, (d, i) in enumerate(zip(assist.drives, JOINT_INDEX, strict=True)):
        qd, qdd, ta = V[3 + i, :], A[3 + i, :], TA[row, :]
        mot, gen, _ = motor_branches(d, ta, qd, qdd)
        if d.i_peak is not None:
            add(ca.vec(ca.vertcat(mot, gen)) / d.k_t, -d.i_peak, d.i_peak, f"{d.joint} peak current [A]")
        if d.v_max is not None:
            emf = d.k_t * d.ratio * qd
            for r in sorted({d.r_cold, d.r_hot}):
                volt = ca.vertcat(emf + r * mot / d.k_t, emf + r * gen / d.k_t)
                add(ca.vec(volt), -d.v_max, d.v_max, f"{d.joint} terminal voltage [V]")
        if d.speed_max is not None:
            add(ca.vec(d.ratio * qd), -d.speed_max, d.speed_max, f"{d.joint} motor speed [rad/s]")
        if d.tau_cont is not None:
            sm = motor_smooth(d, ta, qd, qdd, assist.p_smooth)
            cap = (d.tau_cont * (1.0 - RMS_BACKOFF)) ** 2
            add(ca.dot(w, sm**2), -np.inf, cap, f"{d.joint} mean square motor torque [N^2 m^2]")


def electrical_power(assist: AssistOCP, weights: ca.MX | ca.DM, V: ca.MX, A: ca.MX, TA: ca.MX) -> ca.MX:
    """Mean electrical power of the four drives over the cycle [W] (smoothed tau_m, R_hot); ``weights`` as
    :func:`add_drive_trains`'."""
    w = weights
    total = ca.MX(0.0)  # the same expression as from 0.0: CasADi drops the zero term
    for row, (d, i) in enumerate(zip(assist.drives, JOINT_INDEX, strict=True)):
        qd, qdd = V[3 + i, :], A[3 + i, :]
        sm = motor_smooth(d, TA[row, :], qd, qdd, assist.p_smooth)
        total += ca.dot(w, sm * d.ratio * qd + d.r_hot * (sm / d.k_t) ** 2)
    return total


def wearer_torque(TAU: ca.MX, TA: ca.MX) -> ca.MX:
    """(6, N) the wearer's joint torques: tau less the actuator's at the motored joints (CasADi)."""
    rows = [TAU[k, :] for k in range(TAU.shape[0])]
    for row, i in enumerate(JOINT_INDEX):
        rows[i] = rows[i] - TA[row, :]
    return ca.vertcat(*rows)
