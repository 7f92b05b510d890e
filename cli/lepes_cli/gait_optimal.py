"""`lepes gait --method optimal`: its options, its run and its report (the parsing stays in gait.py)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from lepes_dyn.pipelines.gait.optimal import max_torque_of, ocp_options  # noqa: F401  (gait.py and tests use them here)

from .common import assist_text, gait_json, requirement_lines, warn_ratings, whole_cycle_label
from .progress import progress
from .ui import Out, status_line

if TYPE_CHECKING:
    from lepes_dyn.pipelines.gait.result import Designed, GaitRun, OsimBody, Trunk


def osim_label(osim: Path, params) -> str:
    """The model of ``lepes gait --osim``: the OpenSim body on lepes' joints, with or without the exoskeleton."""
    exo = "with the exoskeleton" if params.has_exoskeleton else "alone (no exoskeleton)"
    return f"OpenSim model {osim.name} ({params.num('wearer_mass'):.1f} kg) on lepes' joints, {exo}"


def run_and_report(
    say: Out, lm, options, ocp, output: Path, params, events: Path | None, write, label: str,
    body: OsimBody | None = None, rate: float | None = None,
) -> None:  # fmt: skip
    """Solve, write (``write(run, output, params, events)``) and print the optimal cycle; ``label`` is the
    run's model in the sidecar, ``body`` the subject's (``lepes gait --osim``: the model and how it was made)."""
    from dataclasses import replace

    from lepes_dyn.pipelines.gait.optimal import run_optimal

    with progress(enabled=False if say.quiet else None, command="lepes gait") as bar:
        bar.stage("solving the optimal control problem (IPOPT)")
        run = run_optimal(lm, options, ocp, rate)
        run = replace(run, info=replace(run.info, model=label, osim=body))
        bar.stage("writing outputs and plots")
        paths = write(run, output, params, events)
    report(say, run, params)
    say.line("wrote " + ", ".join(p.name for p in paths))
    gait_json(say, "lepes gait", paths, run, params)


def trunk_line(say: Out, trunk: Trunk | None) -> None:
    """The pitching trunk's line (with a wearer and ``--trunk trial``), else nothing."""
    if trunk is not None and trunk.q_lumbar_deg_range is not None and trunk.tau_lumbar_peak_abs_N_m is not None:
        lo, hi = trunk.q_lumbar_deg_range
        say.line(
            f"trunk: q_lumbar {lo:.1f} to {hi:.1f} deg (+ = flexion), peak |tau_lumbar| "
            f"{trunk.tau_lumbar_peak_abs_N_m:.1f} N m (the wearer's back muscles)"
        )


def _spans(pct: list[float]) -> str:
    """Cycle per cents as a short list: the first and last when there are more than three."""
    if len(pct) <= 3:
        return ", ".join(f"{p:.1f}" for p in pct)
    return f"{pct[0]:.1f}..{pct[-1]:.1f}"


def ground_warning(say: Out, counts: dict[str, int], nodes: int, contact_height_m: float) -> None:
    """A warning when knots failed ``check:ground``: a point in contact more than 1 mm off the ground (the
    stance rows' alternating mode on a coarse mesh, docs/gait.md, Limitations) or a swing point below it."""
    from lepes_dyn.gait.optimal.report import TOL_DRIFT, TOL_GROUND

    bad = sum(n for status, n in counts.items() if "ground" in status.removeprefix("check:").split("+"))
    if not bad:
        return
    text = (
        f"{bad} of {nodes} knots are check:ground (a foot point below the ground beyond {1000 * TOL_DRIFT:g} mm "
        f"in contact or {TOL_GROUND:g} m off it); the points in contact are at most "
        f"{1000 * contact_height_m:.2f} mm off the ground"
    )
    if contact_height_m > TOL_DRIFT:
        text += (
            ": the stance rows hold the contact velocity, not its acceleration, and on a coarse mesh the height "
            "steps up and down from knot to knot (docs/gait.md, Limitations); more --nodes shrink it"
        )
    say.warn(text)


def report(say: Out, run: GaitRun, params) -> None:
    """The optimal cycle's report: solver, tracking, forces, the Pinocchio check, statuses, the summary."""
    from lepes_dyn.pipelines.gait.result import reported_rows
    from lepes_dyn.report.summary import table_text

    info, o, st = run.info, run.info.optimal, run.info.stride
    assert o is not None and st is not None  # the optimal gait's run
    s, designed = o.solver, info.designed
    designed_text = "assistance designed by the optimiser (--assist optimal)"
    assist = designed_text if designed is not None else assist_text(params)
    say.line(f"model mass {info.model_mass_kg:.2f} kg; {assist}")
    say.line(
        f"cadence {st.cadence_steps_per_min:.1f} steps/min, stride {st.time_s:.3f} s, "
        f"stride length {st.length_m:.3f} m, speed {st.speed_m_s:.3f} m/s, {info.samples} samples"
    )
    say.line(
        f"optimal control: IPOPT {s.status} in {s.iterations} iterations, {s.solve_time_s:.1f} s "
        f"(CPU {s.solve_cpu_s:.1f} s; + {s.build_time_s:.1f} s to build); {s.nodes} nodes "
        f"(cubic-spline collocation, knots on the contact events); "
        f"largest constraint violation {s.largest_constraint_violation:.1e}"
    )
    say.line("tracking deviation from the measured stride [deg] (RMS / max):")
    say.line("  " + ", ".join(f"{k} {v['rms']:.1f}/{v['max']:.1f}" for k, v in o.tracking_deg.items()))
    say.line(
        "  (the task-generator warm start: "
        + ", ".join(f"{k} {v['rms']:.1f}/{v['max']:.1f}" for k, v in o.warm_start_tracking_deg.items())
        + ")"
    )
    pv, ph = o.peak_vertical_force_bw, o.peak_horizontal_force_bw
    acc = o.com_acceleration_range_m_s2
    say.line(
        f"peak ground force per body weight: vertical l {pv['l']:.2f}, r {pv['r']:.2f}; horizontal l "
        f"{ph['l']:.2f}, r {ph['r']:.2f}; mean vertical / m g {o.mean_vertical_force_over_mg:.9f}; "
        f"CoM acceleration x {acc['x'][0]:.1f}..{acc['x'][1]:.1f}, z {acc['z'][0]:.1f}..{acc['z'][1]:.1f} m/s^2"
    )
    res = info.base_residual_max_abs
    say.line(
        f"Pinocchio under the optimiser's forces: max |tau_opt - tau| {o.tau_difference_max_N_m:.1e} N m; "
        f"base residual max |Fx| {res['Fx_N']:.1e} N, |Fz| {res['Fz_N']:.1e} N, |My| {res['My_N_m']:.1e} N m; "
        f"contact points at most {1000 * o.contact_point_speed_max_m_s:.2f} mm/s, "
        f"{o.contact_point_acceleration_max_m_s2:.1e} m/s^2 at the knots"
    )
    err = o.interval_error
    lo, hi = err.worst_interval_pct
    say.line(
        f"error estimate per interval (base residual at its midpoint, {err.base_residual_unit}): worst "
        f"{err.max_base_residual_bw:.1e} on {lo:.1f}-{hi:.1f} % of the stride (all in gait.json)"
    )
    if o.active_torque_bounds:
        say.line(
            "active torque bounds (--max-torque): "
            + "; ".join(
                f"{j} at {b.bound_N_m:g} N m on {len(b.points)} of {s.nodes} knots "
                f"({_spans(b.cycle_pct)} % of the stride)"
                for j, b in o.active_torque_bounds.items()
            )
        )
    if o.dense is not None:
        d = o.dense
        c = d.contact_residual_between_points
        say.line(
            f"dense output at {d.rate_hz:g} Hz ({d.samples} samples from the collocation polynomials): base "
            f"residual at most {d.base_residual_max_bw:.1e} body weights ({d.base_residual_unit}; ok within "
            f"{d.ok_tolerance_bw:g}); contact residual between the knots: height {1000 * c['height_m']:.3f} mm, "
            f"velocity {1000 * c['velocity_m_s']:.2f} mm/s, acceleration {c['acceleration_m_s2']:.2f} m/s^2"
        )
    say.line(status_line(info.status_counts or {}))
    ground_warning(say, info.status_counts or {}, s.nodes, o.contact_point_height_max_m)
    if designed is not None:
        assist_lines(say, designed)
    trunk_line(say, info.trunk)
    if info.osim is not None:  # lepes gait --osim: what the subject's body is on lepes' joints
        legs = info.osim.osim_leg_lengths_m
        say.line(
            f"OpenSim body: thigh {legs['l'][0]:.4f} m, shank {legs['l'][1]:.4f} m (l; r {legs['r'][0]:.4f}, "
            f"{legs['r'][1]:.4f}); torso {info.osim.osim_torso}; {info.osim.osim_approximations}"
        )
    say.line(whole_cycle_label(params))
    say.line(table_text(reported_rows(run, params)))
    requirement_lines(say, run.ratings)
    warn_ratings(run.ratings)


def assist_lines(say: Out, designed: Designed) -> None:
    """``--assist optimal``: the wearer's effort reduction per motored joint and the limits that bind."""
    ref = designed.effort_vs_unassisted_gait

    def joint(j: str, r: dict[str, float]) -> str:
        rms, peak = r["rms_reduction_pct"], r["peak_reduction_pct"]
        return f"{j} {r['rms_N_m']:.1f}/{r['peak_N_m']:.1f} N m ({rms:.0f} %/{peak:.0f} % less)"

    say.line(
        "wearer's torque RMS/peak with the designed assistance (its reduction against the unassisted optimal "
        "gait): " + "; ".join(joint(j, r) for j, r in ref.items())
    )
    eff, alpha = designed.wearer_effort, designed.constant_alpha
    if alpha.alpha is None:
        versus = f"constant share: {alpha.why}"
    else:
        versus = (
            f"{alpha.wearer_effort:.4f} with the largest constant share that meets every limit, alpha = "
            f"{alpha.alpha:g} on the unassisted gait"
        )
    say.line(
        f"wearer's effort sum mean (tau_w / {eff.tau_ref_N_m:.1f} N m)^2: designed {eff.designed:.4f}, "
        f"unassisted {eff.unassisted:.4f}, {versus}"
    )
    act = designed.active_limits_at_knots
    say.line(
        "drive-train limits that bind: "
        + ("; ".join(f"{j} {', '.join(act[j])}" for j in act) if act else "none")
        + f" (energy weight {designed.energy_weight:g})"
    )
