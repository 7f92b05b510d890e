"""The whole-signal state of a ``lepes id`` run: q, v, a (N, 9) from the trajectory read.

Filtered angles and their rates (from the file, or one spline for the joints and a lone base_pitch
together), then the base: from the file (its rates by spline in measured mode, else from the
contacts) or rebuilt from the contacts (:mod:`lepes_dyn.motion.base_motion`). Used by
:func:`lepes_dyn.pipelines.id_run.prepare`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..conventions import JOINTS
from ..errors import InputError
from ..io.trajectory import Trajectory
from ..model.build import LepesModel
from ..motion.base_motion import BasePose, base_rates, rebuild_base
from ..motion.base_pose import coordinate_residuals, frame_coordinates
from ..motion.derivatives import Derivatives, differentiate
from ..motion.filters import lowpass
from .id_options import IDOptions


@dataclass(frozen=True)
class MotionState:
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    source: str
    residual: float = 0.0
    correction: tuple[float, float] = (0.0, 0.0)


def _joint_rates(traj: Trajectory, joints: np.ndarray, opts: IDOptions, pitch: np.ndarray | None = None):
    """Joint angles (smoothed when asked) and rates: from the file where given, else by spline; and the
    Derivatives of ``pitch`` (a base_pitch column without the rest of the base) when it goes through the
    same spline as the joints (one solve for all seven columns), else None."""
    if traj.qd is not None and traj.qdd is not None:
        return joints, traj.qd, traj.qdd, None
    names = tuple(traj.columns.get(f"q_{j}", f"q_{j}") for j in JOINTS)
    if pitch is not None:
        joints, names = np.column_stack([joints, pitch]), (*names, "base_pitch")
    d = differentiate(traj.t, joints, periodic=opts.periodic, smooth=opts.smooth, names=names)
    p = None if pitch is None else Derivatives(d.y[:, 6], d.yd[:, 6], d.ydd[:, 6])
    y, yd, ydd = d.y[:, :6], d.yd[:, :6], d.ydd[:, :6]
    return y, yd if traj.qd is None else traj.qd, ydd if traj.qdd is None else traj.qdd, p


def _contact_error(pose, traj: Trajectory, tol: float) -> None:
    """Refuse the first sample whose contact residual exceeds ``tol``."""
    if pose.residual.max() > tol:
        k = int(np.argmax(pose.residual > tol))
        raise InputError(
            f"contact {pose.worst[k]} residual {pose.residual[k]:.3g} exceeds the contact tolerance {tol:g} "
            f"(phase {traj.phases[k].name}; the motion does not keep this contact on the ground)",
            path=traj.path,
            row=int(traj.rows[k]),
        )


def _rates(lm: LepesModel, q, qd, qdd, traj: Trajectory, pitch_rates, *, pitch_always: bool, coordinates=None):
    """The base's rates from the contacts (projected where the joints' rates came from a spline)."""
    return base_rates(
        lm, q, qd, qdd, traj.phases, pitch_rates=pitch_rates, project=traj.qd is None,
        pitch_always=pitch_always, rows=traj.rows, path=traj.path, coordinates=coordinates,
    )  # fmt: skip


def motion_state(lm: LepesModel, traj: Trajectory, opts: IDOptions, cutoff: float | None) -> MotionState:
    """q, v, a (N, 9): filtered angles, their rates, and the base from the file or the contacts."""
    t, measured = traj.t, opts.distribution == "measured"
    joints, base, pitch = traj.joints, traj.base, traj.base_pitch
    if cutoff is not None:
        joints = lowpass(t, joints, cutoff, what=f"{traj.path} angles")
        base = None if base is None else lowpass(t, base, cutoff, what=f"{traj.path} base")
        pitch = None if pitch is None else lowpass(t, pitch, cutoff, what=f"{traj.path} base_pitch")
    joints, qd, qdd, p = _joint_rates(traj, joints, opts, pitch if base is None else None)
    if base is None and traj.phases is None:
        raise InputError(
            "no base columns (base_x, base_z, base_pitch) and no phase to rebuild the base from the contacts: "
            "give one of them",
            path=traj.path,
        )
    if base is not None and measured:  # no contacts to follow: the base's rates by spline
        b = differentiate(
            t, base, periodic=opts.periodic, smooth=opts.smooth, trend=np.array([True, False, False]),
            names=("base_x", "base_z", "base_pitch"),
        )  # fmt: skip
        return MotionState(
            np.column_stack([b.y, joints]), np.column_stack([b.yd, qd]), np.column_stack([b.ydd, qdd]), "file"
        )
    if base is not None:  # the given pose must keep the contacts; the base rates follow from them
        # The spline first: its banded system (~250 MB at 1e6 samples) is gone before q and the check exist.
        p = differentiate(t, base[:, 2], periodic=opts.periodic, names=("base_pitch",))
        q = np.column_stack([base, joints])
        # The contact check reads the frames' coordinates base_rates computes anyway (one kinematics pass),
        # so it runs after: with the pitch's rates given, base_rates raises nothing the check would have.
        coords = frame_coordinates(len(q))
        rates = _rates(lm, q, qd, qdd, traj, (p.yd, p.ydd), pitch_always=False, coordinates=coords)
        residual, worst = coordinate_residuals(coords, traj.phases)
        pose = BasePose(base=base, residual=residual, worst=worst)
        del coords
        _contact_error(pose, traj, opts.contact_tol)
    else:
        pitch_rates = None
        if pitch is not None:
            if p is None:  # the joints' rates came from the file
                p = differentiate(t, pitch, periodic=opts.periodic, smooth=opts.smooth, names=("base_pitch",))
            pitch, pitch_rates = p.y, (p.yd, p.ydd)
        pose = rebuild_base(lm, joints, traj.phases, pitch=pitch, path=traj.path, rows=traj.rows)
        q = np.column_stack([pose.base, joints])
        _contact_error(pose, traj, opts.contact_tol)
        rates = _rates(lm, q, qd, qdd, traj, pitch_rates, pitch_always=True)
    correction = (float(rates.v_correction.max()), float(rates.a_correction.max()))
    source = "file" if base is not None else "contacts"
    return MotionState(q, rates.v, rates.a, source, float(pose.residual.max()), correction)


def share_arrays(traj: Trajectory, st: MotionState) -> Trajectory:
    """``traj`` with each array that equals its part of q, v, a (unfiltered angles, a given base, rates used
    as given) replaced by a view of it: one copy of the numbers (~170 MB less at a million samples)."""

    def same(x: np.ndarray | None, y: np.ndarray) -> np.ndarray | None:
        return y if x is not None and x.shape == y.shape and np.array_equal(x, y) else x

    return replace(
        traj,
        joints=same(traj.joints, st.q[:, 3:]),
        base=same(traj.base, st.q[:, :3]),
        qd=same(traj.qd, st.v[:, 3:]),
        qdd=same(traj.qdd, st.a[:, 3:]),
    )
