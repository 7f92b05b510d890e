"""Settings of the tracking OCP: the objective's weights, the solver options and their validated ranges.

Every weight multiplies a time mean over the stride of a dimensionless square (trapezoidal weights
on the knots of the phase-wise mesh), so that the objective converges as the mesh is refined and
the weights do not change with --nodes or with the body weight:

- tracking: ``(q_j - q_ref_j)^2`` per joint and for the pelvis pitch, in rad^2 (1 rad = 1);
- effort: ``(tau / tau_ref)^2`` summed over the joints with ``tau_ref = M g * 0.1 m`` (about 1 N m/kg),
  ``(lambda / (M g))^2`` summed over the contact-point force components;
- smoothness: the squared rates of the same quantities times t_s = :data:`SMOOTH_TIME`, ``(t_s da/dt / a_ref)^2``
  with ``a_ref = 100 rad/s^2`` (m/s^2 on the base), ``(t_s dtau/dt / tau_ref)^2`` and ``(t_s dlambda/dt / (M g))^2``.
  Unlike node-to-node differences (the former scheme's, which faded as the mesh was refined and so
  let ever sharper transients through), the rates' integrals are properties of the motion, not of
  the mesh: they make the continuous problem's solution smooth on a time scale the default mesh
  resolves, which is what lets the loads converge (docs/gait.md, Convergence);
- contact acceleration: ``(a_p / 1 m/s^2)^2`` of each point on the ground at each knot, off by default (0).
  Measured on the 75 kg wearer at 50 nodes (24 Dec 2026): at 0.01 the largest contact acceleration at a
  knot falls from 4.4 to 0.41 m/s^2 and the stance drift from 0.33 to 0.04 mm, but the hip peaks then
  move 7 % from 50 to 100 nodes instead of 5 %; at 1 the peaks are distorted by up to 40 %. Neither
  meets ``lepes id``'s 1 mm/s^2, and the loads' convergence comes first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...core.errors import ParameterError

if TYPE_CHECKING:
    from ...model.params import Params
    from .assist import AssistOCP

TAU_REF_ARM = 0.1  # [m] tau_ref = M g * TAU_REF_ARM
A_REF = 100.0  # [rad/s^2] (and m/s^2) scale of the acceleration smoothness term
ACC_REF = 1.0  # [m/s^2] scale of the contact-point acceleration penalty
SMOOTH_TIME = 120.0 / 97.2 / 50  # [s] t_s of the smoothness terms (module docstring): 24.7 ms
BARRIERS = ("adaptive", "monotone")  # IPOPT's mu_strategy values (OCPOptions.barrier)

VALID_RANGES: dict[str, tuple[float, float, str]] = {
    "cadence": (70.0, 130.0, "steps/min"),
    "payload": (0.0, 20.0, "kg"),
    "wearer_mass": (50.0, 110.0, "kg"),
    "wearer_height": (1.5, 2.0, "m"),
    "nodes": (20, 200, "nodes"),
    "mu": (0.3, 1.5, "-"),
}
"""The settings the optimal gait is validated over (tests cover the corners), as (low, high, unit)."""


def default_max_torque(params: Params) -> tuple[float | None, ...]:
    """The default |tau| bounds [N m] per joint (JOINTS order) for the model of ``params``.

    The exoskeleton alone: the motors carry every torque, so hips and knees are bounded by the
    motor's peak torque through the gearbox (``<j>_peak_torque * <j>_gear_ratio * <j>_gear_efficiency``,
    the URDF's effort limit) and the unmotored ankles by ``ankle_max_effort`` (their passive
    structure). With a wearer, none: the motors deliver ``tau_exo + alpha tau_wearer`` and the
    wearer's muscles the rest, so the total joint torque is not the motors' to bound.
    """
    from ...core.conventions import JOINTS

    if params.num("wearer_mass") > 0:
        return (None,) * len(JOINTS)
    out = []
    for joint in JOINTS:
        side, name = joint.split("_")
        if name == "ankle":
            out.append(params.side(side, "ankle_max_effort"))
        else:
            out.append(
                params.side(side, f"{name}_peak_torque")
                * params.side(side, f"{name}_gear_ratio")
                * params.side(side, f"{name}_gear_efficiency")
            )
    return tuple(float(x) for x in out)


def check_range(name: str, value: float, option: str | None = None) -> None:
    """Refuse ``value`` outside :data:`VALID_RANGES` [name] with a one-line ParameterError."""
    lo, hi, unit = VALID_RANGES[name]
    flag = option or f"--{name.replace('_', '-')}"
    if not (np.isfinite(value) and lo <= value <= hi):
        raise ParameterError(
            name, f"{flag} {value:g}: the optimal gait is validated for {lo:g} to {hi:g} {unit}", value
        )


@dataclass(frozen=True)
class Weights:
    """Objective weights (see the module docstring for the normalisations).

    Attributes:
        joints: Tracking of the six joint angles [per rad^2].
        pelvis: Tracking of the pelvis pitch [per rad^2].
        tau: Effort ``(tau / tau_ref)^2``. lam: Contact force ``(lambda / M g)^2``.
        smooth_a: Squared rate of the accelerations (jerk). smooth_tau: Of the torques.
        smooth_lam: Of the contact forces.
        contact_acc: The classical accelerations of the contact points on the ground at the knots,
            ``(a_p / a_ref)^2`` with a_ref = :data:`ACC_REF`, summed over the rows and averaged over the knots
            (:mod:`lepes_dyn.gait.optimal.problem`: the contacts are held at velocity level, their acceleration
            penalised only with a weight above 0; the default 0 leaves it to the smoothness terms).
    """

    joints: float = 1.0
    pelvis: float = 1.0
    tau: float = 1e-2
    lam: float = 1e-3
    smooth_a: float = 1e-3
    smooth_tau: float = 1e-3
    smooth_lam: float = 0.1
    contact_acc: float = 0.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value >= 0):
                raise ParameterError(f"weight {name}", f"weight {name}={value!r}: expected a number >= 0", value)


@dataclass(frozen=True)
class OCPOptions:
    """Options of the tracking problem.

    Attributes:
        nodes: Intervals (= knots) of the mesh over the stride (every output sample of the default output is a knot).
        mu: Friction coefficient of the contact points [-].
        clearance: Least swing-foot height over 20-80 % of each swing [m] (ramps from 0 at toe off
            and to 0 at heel strike over the first and last 20 %).
        max_torque: Per joint bound on |tau| [N m] (JOINTS order), None entries unbounded.
        weights: Objective weights.
        tol: IPOPT tol and constr_viol_tol.
        max_iter: IPOPT iteration limit (per attempt).
        barrier: IPOPT barrier-parameter strategies tried in turn from the same warm start until one
            succeeds: the adaptive update is fast where it works (40-60 iterations on the defaults)
            but can stall (the 110 kg wearer at 130 steps/min ran out of 500 iterations after the
            warm start changed); the monotone Fiacco-McCormick update then converged (320), with three
            times ``max_iter`` (the 20 kg payload on that wearer needed 533).
        assist: The designed assistance (:mod:`lepes_dyn.gait.optimal.assist`: actuator torques as unknowns
            under the drive trains' limits, the wearer's effort in the objective); None (the default): no
            split, the problem as without it.
        reuse: Build the NLP with the case's numbers (the model's inertial data, the stride, the knots, the
            reference, the trunk's pitch) as its parameters and keep IPOPT's solver for the next problem of the
            same structure in this process (a sweep: most of a case's cost is that build). Its solution agrees
            with the default's to the solver's tolerance, not bit for bit; with the same inputs it is the same
            whichever case built the solver. False (the default): the numbers are constants of a new NLP.
    """

    nodes: int = 50
    mu: float = 0.8
    clearance: float = 0.01
    max_torque: tuple[float | None, ...] = (None,) * 6
    weights: Weights = field(default_factory=Weights)
    tol: float = 1e-9
    max_iter: int = 500
    barrier: tuple[str, ...] = ("adaptive", "monotone")
    assist: AssistOCP | None = None
    reuse: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.nodes, int | np.integer):
            raise ParameterError("nodes", f"--nodes {self.nodes!r}: expected an integer", self.nodes)
        check_range("nodes", self.nodes)
        check_range("mu", self.mu)
        if len(self.max_torque) != 6:
            raise ParameterError("max_torque", f"max_torque: expected 6 values, got {len(self.max_torque)}")
        for value in self.max_torque:
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ParameterError("max_torque", f"--max-torque {value!r}: expected a positive torque [N m]", value)
        # IPOPT's mu_strategy values; at least one, or there is no attempt to report on.
        if not (isinstance(self.barrier, tuple) and self.barrier and all(b in BARRIERS for b in self.barrier)):
            raise ParameterError(
                "barrier",
                f"barrier={self.barrier!r}: expected a non-empty tuple of {', '.join(BARRIERS)}",
                self.barrier,
            )
        if not (isinstance(self.max_iter, int | np.integer) and self.max_iter >= 1):
            raise ParameterError("max_iter", f"max_iter={self.max_iter!r}: expected an integer >= 1", self.max_iter)
        if not (np.isfinite(self.tol) and self.tol > 0):
            raise ParameterError("tol", f"tol={self.tol!r}: expected a number > 0", self.tol)
        if self.assist is not None:
            from .assist import AssistOCP

            if not isinstance(self.assist, AssistOCP):
                raise ParameterError("assist", f"assist={self.assist!r}: expected an AssistOCP or None")
