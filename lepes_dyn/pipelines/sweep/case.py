"""One case of a design sweep: the ``lepes gait`` pipeline on one set of inputs, reduced to a flat row.

A case is a mapping of input names to values (the sweep's fixed settings and this case's axis
values; see docs/sweep.md). :func:`run_case` turns it into the same parameters and generator
options that ``lepes gait`` builds from its command line (``--cadence`` -> stride time 120 /
cadence, ``--payload`` -> ``payload_mass``, ``--assist`` -> ``assist_fraction``, ``--no-exo`` ->
``exoskeleton=off``, any other name -> ``--set name=value``), runs the pipeline functions of
``lepes gait`` (:func:`lepes_dyn.pipelines.gait.run.run_builtin`, or :func:`~lepes_dyn.pipelines.gait.run.run_measured`
for a measured trial) and reduces the run to :data:`OUTPUTS`. Nothing here computes dynamics itself.

Each step of a case is a function of the run and its :class:`CaseContext` that returns a flat
``{name: value}`` dict (:data:`STEPS`); sizing (``lepes size``) plugs in as one more step.

Conventions of the outputs: SI units (the unit is in :data:`OUTPUTS`); ``peak_abs_*`` is the
largest magnitude over the stride (sign dropped), ``rms_*`` the root mean square over the samples;
torques are generalized forces along +q (README, Conventions); electrical energy counts only
the positive electrical power (no regeneration credited), integrated with the summary's sample
weights (uniform on the periodic built-in cycle, trapezoidal on a measured stride).
"""

from __future__ import annotations

import os
import socket
import tempfile
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...core.conventions import JOINTS, MOTORED_JOINTS
from ..gait.scenario import NAMED_PARAMS, Scenario, scenario_params

if TYPE_CHECKING:
    from ...model.params import Params
    from ...sizing.candidate import Options

GAIT_OPTIONS = ("cadence", "method", "samples", "harmonics", "distribution", "nodes", "max_torque", "mu")
"""Inputs that set the built-in cycle (generator, optimal-gait options) or the force distribution (not the model)."""
CATALOGUE = ("motor", "gear")
"""Catalogue parts on the motored joints, as ``lepes gait --motor/--gear``: ``hip=A,knee=B``; a bare name: all four."""
SIZING = ("ambient", "supply_voltage", "max_current", "current_multiple", "duty_max")
"""``lepes size``'s rating options (``--ambient`` [°C], ``--supply-voltage`` [V], ``--max-current`` [A],
``--current-multiple``, ``--duty-max``) for the rating step; unset: lepes size's defaults."""
SCENARIO = (*GAIT_OPTIONS, *NAMED_PARAMS, "no_exo", "trial", *CATALOGUE, *SIZING)
"""Every input name that is not a model parameter."""

_PER_JOINT = (
    ("peak_abs_tau", "N m"),
    ("rms_tau", "N m"),
    ("peak_abs_speed", "rad/s"),
    ("peak_abs_power", "W"),
    ("work_pos", "J"),
    ("work_neg", "J"),
)
_PER_MOTOR = (
    ("peak_abs_motor_tau", "N m"),
    ("rms_motor_tau", "N m"),
    ("peak_abs_motor_speed", "rad/s"),
    ("peak_abs_current", "A"),
    ("rms_current", "A"),
    ("peak_abs_elec_power", "W"),
    ("elec_energy", "J"),
)
_AGGREGATE = (
    ("peak_abs_motor_tau_max", "N m"),
    ("rms_motor_tau_max", "N m"),
    ("peak_abs_motor_speed_max", "rad/s"),
    ("peak_abs_elec_power_max", "W"),
    ("elec_energy_per_stride_J", "J"),
    ("elec_energy_per_km_Wh", "Wh/km"),
    ("model_mass_kg", "kg"),
    ("stride_time_s", "s"),
    ("speed_m_s", "m/s"),
    ("n_samples", "-"),
    ("samples_flagged", "-"),
    ("base_moment_max_N_m", "N m"),
    ("solver_status", "-"),
    ("solver_time_s", "s"),
)
RATING_CHECKS = (
    "rms_torque",
    "peak_torque",
    "winding_temperature",
    "peak_current",
    "max_speed",
    "voltage",
    "gear_rated_torque",
    "gear_average_torque",
    "gear_repeated_peak",
    "gear_momentary_peak",
    "gear_max_input_speed",
    "gear_average_input_speed",
)
"""The rating checks of lepes_dyn.sizing (checks.LABELS), each as ``margin_<check>_<joint>`` = limit / value."""
_RATINGS = (
    ("worst_rating_margin", "-"),
    ("rating_violations", "-"),
    ("n_rating_violations", "-"),
    ("drive_mass_kg", "kg"),
)
ASSIST_OUTPUTS = ("wearer_rms_reduction_pct", "wearer_peak_reduction_pct")
"""``assist: optimal``: the wearer's RMS and peak torque reduction per motored joint against the unassisted optimal
gait [%] (gait.json's ``assistance_optimal.effort_vs_unassisted_gait``); empty for any other assistance."""
OUTPUTS: dict[str, str] = {
    **{f"{k}_{j}": u for k, u in _PER_JOINT for j in JOINTS},
    **{f"{k}_{j}": u for k, u in _PER_MOTOR for j in MOTORED_JOINTS},
    **dict(_AGGREGATE),
    **{f"margin_{c}_{j}": "-" for c in RATING_CHECKS for j in MOTORED_JOINTS},
    **dict(_RATINGS),
    **{f"{k}_{j}": "%" for k in ASSIST_OUTPUTS for j in MOTORED_JOINTS},
}
"""Every output column of a case and its unit."""
META: dict[str, str] = {"status": "-", "error": "-", "time_s": "s", "cpu_s": "s", "host": "-", "worker_pid": "-"}
"""Columns every row carries besides its inputs and outputs."""


def case_scenario(inputs: Mapping[str, Any]) -> Scenario:
    """The case's cycle, as ``lepes gait --method/--cadence/--samples/...`` asks for it (checked there)."""
    kw: dict[str, Any] = {k: inputs[k] for k in ("method", "cadence", "samples", "nodes", "harmonics") if k in inputs}
    if "mu" in inputs:
        kw["mu"] = float(inputs["mu"])
    if inputs.get("max_torque") is not None:
        kw["max_torque"] = str(inputs["max_torque"])
    return Scenario(**kw)


def catalogue_items(value: str) -> list[str]:
    """A ``motor``/``gear`` input as ``--motor`` items: ``hip=A,knee=B``; a bare name sets hip and knee."""
    out: list[str] = []
    for item in (v.strip() for v in str(value).split(",") if v.strip()):
        out += [item] if "=" in item else [f"hip={item}", f"knee={item}"]
    return out


def case_params(inputs: Mapping[str, Any]) -> Params:
    """The model parameters of a case, as ``lepes gait`` builds them (--set, named options, --motor/--gear).

    Raises:
        ParameterError: A value out of range, or ``assist`` without a wearer. UnknownCatalogueNameError: A part name.
    """
    sets = [
        f"{name}={value!r}" if isinstance(value, float) else f"{name}={value}"
        for name, value in inputs.items()
        if name not in SCENARIO
    ]
    named = {k: inputs[k] for k in NAMED_PARAMS if k in inputs}
    if designed_assist(inputs):  # assist: optimal designs the profile; no share alpha
        named["assist"] = None
    motors, gears = (catalogue_items(inputs[k]) if k in inputs else [] for k in CATALOGUE)
    return scenario_params(sets, None, named, bool(inputs.get("no_exo")), motors, gears)


def designed_assist(inputs: Mapping[str, Any]) -> bool:
    """``assist: optimal`` (``lepes gait --assist optimal``), not a share alpha."""
    value = inputs.get("assist")
    return isinstance(value, str) and value.strip().lower() == "optimal"


def drive_mass(inputs: Mapping[str, Any], params: Params) -> float:
    """Motors + gearboxes of the four motored joints [kg]: a joint with catalogue parts counts their datasheet
    masses (NaN when either is not public, or only one of motor and gearbox is named); a joint without counts
    the model's ``<joint>_motor_mass`` (motor with gearbox)."""
    from ...sizing.catalogue import gear, motor
    from ...sizing.select import parse_fixed

    motors, gears = (parse_fixed(catalogue_items(inputs[k]), k) if k in inputs else {} for k in CATALOGUE)
    total = 0.0
    for joint in MOTORED_JOINTS:
        if joint not in motors and joint not in gears:
            total += params.num(f"{joint}_motor_mass")
            continue
        m = motor(motors[joint]).mass if joint in motors else None
        g = gear(gears[joint]).mass if joint in gears else None
        total += float("nan") if m is None or g is None else m + g
    return total


def sizing_options(inputs: Mapping[str, Any]) -> Options | None:
    """The case's ``lepes size`` options (:class:`lepes_dyn.sizing.candidate.Options`), None when it sets none.

    Raises:
        ParameterError: A value ``lepes size`` refuses (checked by the options themselves).
    """
    given: dict[str, Any] = {k: float(inputs[k]) for k in SIZING if k in inputs}  # SIZING: float options only
    if not given:
        return None
    from ...sizing.candidate import Options

    return Options(**given)


@dataclass(frozen=True)
class CaseContext:
    """What the steps of a case need beside its gait run.

    Attributes:
        params: The case's model parameters. periodic: The run is one periodic built-in cycle (False: a
            measured stride). drive_mass: The motors' and gearboxes' mass [kg] (:func:`drive_mass`).
        sizing: The case's rating options (:func:`sizing_options`; None: the model's own check).
        speed: A measured trial's walking speed [m/s] as its spec gives it (None: not given).
    """

    params: Params
    periodic: bool
    drive_mass: float
    sizing: Options | None = None
    speed: float | None = None


def _gait_run(inputs: Mapping[str, Any], folder: Path) -> tuple[Any, CaseContext]:
    """Build the model in this process and run the ``lepes gait`` pipeline; returns (GaitRun, its context)."""
    from ...model.build import build_model
    from ..gait.optimal import run_optimal
    from ..gait.run import run_builtin, run_measured

    distribution = str(inputs.get("distribution", "min-torque"))
    params = case_params(inputs)
    lm = build_model(params)
    ctx = CaseContext(params, True, drive_mass(inputs, params), sizing_options(inputs))
    trial = inputs.get("trial")
    if trial is None:
        gait, ocp = case_scenario(inputs).cycle(params)
        if designed_assist(inputs):
            ocp = _designed_ocp(params, ocp, ctx)
        if ocp is not None:
            # A worker's later cases of the same structure reuse this one's IPOPT solver. Not with designed
            # assistance: that NLP has optima close in cost, and the reusable NLP's rounding (not its solution)
            # led IPOPT to another one (the wearer's RMS reduction 43.0 % against lepes gait's 43.7 %).
            return run_optimal(lm, gait, replace(ocp, reuse=ocp.assist is None)), ctx
        return run_builtin(lm, gait, distribution), ctx
    files = {role: folder / name for role, name in trial["files"].items()}
    run = run_measured(
        lm, files["mot"], files["grf"], files.get("xml"), trial.get("cycle"), trial.get("limits", "error")
    )
    speed = trial.get("speed")
    return run, replace(ctx, periodic=False, speed=None if speed is None else float(speed))


def _designed_ocp(params: Params, ocp: Any, ctx: CaseContext) -> Any:
    """The case's OCP options with the designed assistance of its motors, at its sizing options (as
    ``lepes gait --assist optimal``, the same refusals)."""
    from ...core.errors import InputError
    from ..gait.assist import assist_ocp

    if not params.has_exoskeleton or params.num("wearer_mass") <= 0 or ocp is None:
        raise InputError("assist: optimal needs a wearer, the exoskeleton and the optimal gait of the built-in stride")
    return replace(ocp, assist=assist_ocp(params, ctx.sizing))


def gait_outputs(run: Any, ctx: CaseContext) -> dict[str, Any]:
    """The gait step: peaks, RMS, work and electrical energy of one run (see the module docstring)."""
    import numpy as np

    from ...sizing.load import sample_weights

    out: dict[str, Any] = {}
    rows = {r["joint"]: r for r in run.rows if r["phase"] == "all"}
    for j, joint in enumerate(JOINTS):
        for key in ("peak_abs_tau", "rms_tau", "peak_abs_power", "work_pos", "work_neg"):
            out[f"{key}_{joint}"] = float(rows[joint][key])
        out[f"peak_abs_speed_{joint}"] = float(np.max(np.abs(run.v[:, 3 + j])))
    dt = sample_weights(run.t, periodic=ctx.periodic)
    for joint in MOTORED_JOINTS:
        for key in ("peak_abs_motor_tau", "rms_motor_tau", "peak_abs_motor_speed", "peak_abs_elec_power"):
            out[f"{key}_{joint}"] = float(rows[joint][key])
        current = run.motor.current[joint]
        out[f"peak_abs_current_{joint}"] = float(np.max(np.abs(current)))
        out[f"rms_current_{joint}"] = float(np.sqrt(np.mean(current**2)))
        out[f"elec_energy_{joint}"] = float(np.sum(np.clip(run.motor.elec_power[joint], 0.0, None) * dt))
    for key in ("peak_abs_motor_tau", "rms_motor_tau", "peak_abs_motor_speed", "peak_abs_elec_power"):
        out[f"{key}_max"] = max(out[f"{key}_{j}"] for j in MOTORED_JOINTS)
    info = run.info
    stride = info.stride
    energy = sum(out[f"elec_energy_{j}"] for j in MOTORED_JOINTS)
    if ctx.periodic and stride is not None:
        stride_time, speed = float(stride.time_s), float(stride.speed_m_s)
    else:  # a measured stride: its duration; the speed as given (a treadmill trial's pelvis hardly moves)
        stride_time = float(dt.sum())
        speed = ctx.speed if ctx.speed is not None else float("nan")
    out["elec_energy_per_stride_J"] = float(energy)
    # Wh/km, as lepes size states the battery: J per stride / (m per stride) x 1000 m / 3600 J per Wh
    per_km = energy / (speed * stride_time) * 1000.0 / 3600.0 if speed > 0 else float("nan")
    out["elec_energy_per_km_Wh"] = float(per_km)
    out["model_mass_kg"] = float(info.model_mass_kg)
    out["stride_time_s"], out["speed_m_s"] = stride_time, speed
    out["n_samples"] = len(run.t)
    out["samples_flagged"] = int(sum(1 for s in run.result.status if s != "ok"))
    out["base_moment_max_N_m"] = float(info.base_residual_max_abs["My_N_m"])
    # the optimal gait's IPOPT status and solve time; the heuristic generators have none
    solver = None if info.optimal is None else info.optimal.solver
    out["solver_status"] = "none" if solver is None else str(solver.status)
    out["solver_time_s"] = float("nan") if solver is None else float(solver.solve_time_s)
    return out


def rating_outputs(run: Any, ctx: CaseContext) -> dict[str, Any]:
    """The rating step: every check of the configured motors and gearboxes (``lepes gait``'s per-run check,
    lepes_dyn.sizing.ratings; at the case's sizing options when it sets any, as ``lepes size --ambient ...``)
    with its margin limit / value (< 1: violated; empty: not rated, the limit is not public), the worst margin,
    the violations, and the motors' + gearboxes' mass."""
    out: dict[str, Any] = {f"margin_{c}_{j}": float("nan") for c in RATING_CHECKS for j in MOTORED_JOINTS}
    report = getattr(run, "ratings", None)
    if report is not None and ctx.sizing is not None:  # the same check at the case's options
        from ...sizing.ratings import ratings_of_run

        args = (run.t, run.v, run.a, run.motor.tau_actuator, ctx.periodic, ctx.sizing)
        report = ratings_of_run(ctx.params, *args)
    if report is None:
        return {**out, "worst_rating_margin": float("nan"), "rating_violations": "", "n_rating_violations": 0,
                "drive_mass_kg": float(ctx.drive_mass)}  # fmt: skip
    margins = []
    for joint, ev in report.evaluations.items():
        for check in ev.checks:
            if check.margin is not None:
                out[f"margin_{check.key}_{joint}"] = float(check.margin)
                margins.append(float(check.margin))
    out["worst_rating_margin"] = min(margins) if margins else float("nan")
    out["rating_violations"] = "; ".join(report.violations)
    out["n_rating_violations"] = len(report.violations)
    out["drive_mass_kg"] = float(ctx.drive_mass)
    return out


def assist_outputs(run: Any, ctx: CaseContext) -> dict[str, Any]:
    """The designed assistance's step (:data:`ASSIST_OUTPUTS`; NaN unless the case has ``assist: optimal``)."""
    designed = run.info.designed
    out: dict[str, Any] = {}
    for joint in MOTORED_JOINTS:
        r = designed.effort_vs_unassisted_gait[joint] if designed is not None else {}
        out[f"wearer_rms_reduction_pct_{joint}"] = float(r.get("rms_reduction_pct", float("nan")))
        out[f"wearer_peak_reduction_pct_{joint}"] = float(r.get("peak_reduction_pct", float("nan")))
    return out


STEPS: tuple[Callable[[Any, CaseContext], dict[str, Any]], ...] = (gait_outputs, rating_outputs, assist_outputs)
"""The per-case steps after the gait run, each returning a flat dict of outputs (sizing plugs in here)."""


def run_case(inputs: Mapping[str, Any], files: Mapping[str, bytes] | None = None) -> dict[str, Any]:
    """Run one case in this process; never raises for a case that fails (the row says why).

    Args:
        inputs: The case (JSON-like; a measured trial as ``{"files": {role: name}, "cycle", "speed", "limits"}``).
        files: The bytes of the trial's files by name (written into a private temporary folder,
            so a worker needs no shared filesystem).

    Returns:
        The outputs of every step plus ``status`` ("ok" or "error"), ``error`` (one line, empty when
        ok), ``time_s`` (wall time of the case [s]), ``cpu_s`` (CPU time of the thread that ran it [s]: BLAS
        and solver threads are pinned to 1), ``host`` and ``worker_pid``; ``traceback`` too
        for a failure that is not a :class:`~lepes_dyn.core.errors.LepesError` (a bug).
    """
    from ...core.errors import LepesError, SolveFailedError

    start, start_cpu = time.perf_counter(), time.thread_time()
    record: dict[str, Any] = {"status": "ok", "error": ""}
    try:
        with tempfile.TemporaryDirectory(prefix="lepes-case-") as tmp:
            for name, data in (files or {}).items():
                (Path(tmp) / name).write_bytes(data)
            run, ctx = _gait_run(inputs, Path(tmp))
            for step in STEPS:
                record.update(step(run, ctx))
    except (LepesError, SolveFailedError) as exc:  # the user's input, or a solve that did not succeed (IPOPT)
        record.update(status="error", error=str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
    except Exception as exc:  # a bug: the case becomes an error row with its traceback, the sweep goes on
        record.update(status="error", error=f"internal error {type(exc).__name__}: {exc}".splitlines()[0])
        record["traceback"] = traceback.format_exc()
    record.update(time_s=time.perf_counter() - start, cpu_s=time.thread_time() - start_cpu)
    record.update(host=socket.gethostname(), worker_pid=os.getpid())
    return record
