"""Solve the tracking OCP from the task generator's cycle; the solution on its collocation nodes.

The warm start is the task-space cycle (:mod:`lepes_dyn.gait.task`) at the knots of the phase-wise
mesh (:mod:`lepes_dyn.gait.optimal.mesh`, built on that cycle's schedule), its forces the min-torque
distribution of that cycle split onto the heel and toe points by the centre of pressure. The
reference is the measured stride's fitted pelvis pitch and joint angles at the knot times
(``Gait.reference``), not the warm start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ...dynamics.trunk import trunk_dynamics
from ...model.build import LepesModel
from ...model.trunk import wearer_torso
from ...motion.phases import Phase
from ...motion.schedule import Schedule
from ..trunk import cycle_trunk_pitch, lumbar_of
from .dynamics import Dynamics, build_dynamics
from .mesh import Mesh, build_mesh
from .options import OCPOptions
from .problem import NL, Problem, build_problem

if TYPE_CHECKING:
    from ..cycle import Gait, GaitOptions

FALLBACK_ITER = 3  # iteration limit of a fallback barrier strategy, in multiples of OCPOptions.max_iter


@dataclass(frozen=True)
class OCPSolution:
    """The solved cycle on the N knots of its mesh (t_k = T s_k, knots on the contact events).

    Attributes:
        t: (N,) [s]. q, v, a: (N, 9) [SI]. tau: (N, 6) optimiser's joint torques [N m].
        lam: (N, 8) point forces (Fx, Fz) of l_heel, l_toe, r_heel, r_toe, ground on foot [N].
        phases: Phase per knot. mesh: The knots and their constraints. reference: (N, 7) tracked channels [rad].
        warm_q: (N, 9) the warm start's q. status: IPOPT's return status. success: IPOPT's flag.
        iterations: IPOPT iterations (all attempts). build_time, solve_time: Wall time [s]. build_cpu, solve_cpu:
            CPU time of this process [s] (on a shared machine the one that says what it costs).
        stride_time, stride_length: [s], [m].
        constraint_violation: Largest violation of the NLP's constraints and bounds at the solution
            [N, N m, m, m/s, rad ...: each in its own unit].
        mass: Model mass [kg]. gravity: [m/s^2]. barrier: The IPOPT barrier strategy of the last attempt.
        trunk_pitch: The torso's prescribed world pitch [rad], rate, acceleration at the nodes, each (N,)
            (:mod:`lepes_dyn.gait.trunk`), when the wearer's trunk pitches; None: upright. :attr:`lumbar` is
            q_lumbar and its rates over the solution's pelvis.
        tau_actuator: (N, 6) the actuators' joint-side torques [N m] of designed assistance
            (:mod:`lepes_dyn.gait.optimal.assist`; 0 at the ankles), None without it. The wearer's torques are
            :attr:`tau_wearer`.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    lam: np.ndarray
    phases: list[Phase]
    mesh: Mesh
    reference: np.ndarray
    warm_q: np.ndarray
    status: str
    success: bool
    iterations: int
    build_time: float
    solve_time: float
    build_cpu: float
    solve_cpu: float
    stride_time: float
    stride_length: float
    constraint_violation: float
    mass: float
    gravity: float
    barrier: str = "adaptive"
    trunk_pitch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    tau_actuator: np.ndarray | None = None

    @property
    def tau_wearer(self) -> np.ndarray | None:
        """(N, 6) the wearer's joint torques tau - tau_a [N m] (None without designed assistance)."""
        return None if self.tau_actuator is None else self.tau - self.tau_actuator

    @property
    def lumbar(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """q_lumbar [rad], its rate and acceleration at the nodes (the trunk pitch less the base's); None: upright."""
        return None if self.trunk_pitch is None else lumbar_of(self.trunk_pitch, self.q, self.v, self.a)

    @property
    def active(self) -> np.ndarray:
        """(N, 4) contact points on the ground at each knot (:attr:`Mesh.active`)."""
        return self.mesh.active

    @property
    def weights(self) -> np.ndarray:
        """(N,) the knots' trapezoidal weights [s] (sum: the stride time)."""
        w: np.ndarray = self.mesh.weights * self.stride_time
        return w

    def foot_forces(self) -> np.ndarray:
        """(N, 2, 2) total force (Fx, Fz) per foot (left, right) [N]."""
        lam = self.lam.reshape(-1, 2, 2, 2)  # node, side, point, component
        feet: np.ndarray = lam.sum(axis=2)
        return feet


def split_forces(
    grf: np.ndarray, cop_x: np.ndarray, heel_x: np.ndarray, toe_x: np.ndarray, active: np.ndarray
) -> np.ndarray:
    """(N, 8) point forces from per-foot forces: heel/toe share of Fz by the CoP, Fx in proportion.

    Args:
        grf: (N, 2, 2) per foot (Fx, Fz) [N]. cop_x: (N, 2) [m] (NaN allowed). heel_x, toe_x: (N, 2) [m].
        active: (N, 4) points in contact.
    """
    n = grf.shape[0]
    out = np.zeros((n, NL))
    for i in range(2):
        span = np.where(np.abs(toe_x[:, i] - heel_x[:, i]) > 1e-9, toe_x[:, i] - heel_x[:, i], 1.0)
        share = np.clip(np.nan_to_num((cop_x[:, i] - heel_x[:, i]) / span, nan=0.5), 0.0, 1.0)
        ah, at = active[:, 2 * i], active[:, 2 * i + 1]
        share = np.where(ah & ~at, 0.0, np.where(at & ~ah, 1.0, share))
        f = np.nan_to_num(grf[:, i])
        for p, w in ((2 * i, 1.0 - share), (2 * i + 1, share)):
            out[:, 2 * p] = w * f[:, 0] * active[:, p]
            out[:, 2 * p + 1] = np.maximum(w * f[:, 1], 0.0) * active[:, p]
    return out


def _warm_forces(
    lm: LepesModel, dyn: Dynamics, plan: Mesh, q: np.ndarray, v: np.ndarray, a: np.ndarray, bias: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    from ...dynamics.inverse_dynamics import solve_inverse_dynamics

    res = solve_inverse_dynamics(lm, q, v, a, plan.phases, distribution="min-torque", check_tol=None, base_bias=bias)
    pts = np.array(dyn.points.map(plan.n)(q.T, v.T)[0]).T  # (N, 8)
    heel_x, toe_x = pts[:, [0, 4]], pts[:, [2, 6]]
    lam = split_forces(res.grf, res.cop_x, heel_x, toe_x, plan.loaded)
    tau = np.array(dyn.inverse.map(plan.n)(q.T, v.T, a.T, lam.T)).T[:, 3:]
    return tau, lam


def _q_bounds(lm: LepesModel) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array(lm.model.lowerPositionLimit, dtype=float)
    hi = np.array(lm.model.upperPositionLimit, dtype=float)
    lo[:3], hi[:3] = -np.inf, np.inf
    return lo, hi


def max_violation(problem: Problem, x: np.ndarray, g: np.ndarray) -> float:
    """Largest violation of the constraints and the bounds at (x, g(x)), each in its own unit."""
    parts = [problem.lbg - g, g - problem.ubg, problem.lbx - x, x - problem.ubx]
    return float(max(0.0, *(np.max(p[np.isfinite(p)], initial=0.0) for p in parts)))


def solve_ocp(lm: LepesModel, gait_options: GaitOptions, options: OCPOptions | None = None) -> tuple[OCPSolution, Gait]:
    """Build and solve the OCP for ``lm`` at ``gait_options``' stride time and schedule.

    Args:
        lm: The model (wearer, payload and armature as configured).
        gait_options: :class:`lepes_dyn.gait.cycle.GaitOptions` (stride time, schedule, harmonics);
            its samples and generator are replaced by the nodes and the task generator.
        options: The OCP's options (None: defaults).

    Returns:
        (the solution, the warm-start Gait).
    """
    from ..task_cycle import generate_task_gait

    options = options or OCPOptions()
    n = options.nodes
    meshes: list[Mesh] = []

    def knots(schedule: Schedule) -> np.ndarray:  # the mesh of the task generator's schedule: its knot times [s]
        meshes.append(build_mesh(schedule, n, options.clearance))
        times: np.ndarray = meshes[0].s * gait_options.stride_time
        return times

    warm = generate_task_gait(lm, replace(gait_options, samples=n, generator="task"), knots)
    plan = meshes[0]
    torso = wearer_torso(lm.params)
    pitch = None
    if torso is not None and warm.options.trunk != "upright":
        pitch = cycle_trunk_pitch(warm.t, warm.stride_time)
    dyn = build_dynamics(lm.model, None if pitch is None else torso)
    bias = None
    if pitch is not None:
        assert torso is not None  # pitch is set only with a torso
        base = (warm.q[:, :3], warm.v[:, :3], warm.a[:, :3])
        bias = trunk_dynamics(torso, base, lumbar_of(pitch, warm.q, warm.v, warm.a), dyn.bodies.gravity).base_bias
    tau0, lam0 = _warm_forces(lm, dyn, plan, warm.q, warm.v, warm.a, bias)
    t0, c0 = time.perf_counter(), time.process_time()
    build = solve = build_cpu = solve_cpu = 0.0
    iterations = 0
    prob = build_problem(
        dyn, plan, warm.stride_time, warm.stride_length, warm.reference, _q_bounds(lm), float(warm.q[0, 0]),
        options, None if pitch is None else np.array(pitch),
    )  # fmt: skip
    x0 = np.clip(prob.layout.join(warm.q.T, warm.v.T, warm.a.T, tau0.T, lam0.T), prob.lbx, prob.ubx)
    for attempt, strategy in enumerate(options.barrier):  # the same warm start each time (see OCPOptions.barrier)
        # A fallback gets FALLBACK_ITER times the iterations: the monotone update is slower but steady.
        solver = prob.solver(strategy, options.max_iter * (1 if attempt == 0 else FALLBACK_ITER))
        t1, c1 = time.perf_counter(), time.process_time()
        sol = solver(x0=x0, p=prob.p, lbx=prob.lbx, ubx=prob.ubx, lbg=prob.lbg, ubg=prob.ubg)
        t2, c2 = time.perf_counter(), time.process_time()
        build, solve, build_cpu, solve_cpu = build + t1 - t0, solve + t2 - t1, build_cpu + c1 - c0, solve_cpu + c2 - c1
        t0, c0 = t2, c2
        stats = solver.stats()
        iterations += int(stats["iter_count"])
        if stats["success"]:
            break
    x = np.array(sol["x"]).ravel()
    Q, V, A, TAU, LAM = prob.layout.split(x)
    tau_act = None
    if options.assist is not None:
        from .assist import JOINT_INDEX

        TA = prob.layout.split_assist(x)
        assert TA is not None  # the layout has the actuator block with assistance
        tau_act = np.zeros_like(TAU.T)
        tau_act[:, list(JOINT_INDEX)] = TA.T
    result = OCPSolution(
        t=plan.s * warm.stride_time,
        q=Q.T.copy(),
        v=V.T.copy(),
        a=A.T.copy(),
        tau=TAU.T.copy(),
        lam=LAM.T.copy(),
        phases=plan.phases,
        mesh=plan,
        reference=np.asarray(warm.reference),
        warm_q=warm.q,
        status=str(stats["return_status"]),
        success=bool(stats["success"]),
        iterations=iterations,
        build_time=build,
        solve_time=solve,
        build_cpu=build_cpu,
        solve_cpu=solve_cpu,
        stride_time=warm.stride_time,
        stride_length=warm.stride_length,
        constraint_violation=max_violation(prob, x, np.array(sol["g"]).ravel()),
        mass=dyn.total_mass,
        gravity=dyn.bodies.gravity,
        barrier=strategy,
        trunk_pitch=pitch,
        tau_actuator=tau_act,
    )
    return result, warm
