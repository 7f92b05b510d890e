"""`lepes gait` through typer's CliRunner: outputs, sidecar, exit codes and exact messages."""

from __future__ import annotations

import csv
import json
from importlib.resources import as_file

import numpy as np
import pytest
from lepes_cli.main import app
from typer.testing import CliRunner

OUTPUTS = ("gait.csv", "gait.json", "summary.csv", "gait_torques.png", "gait_grf.png", "gait_motors.png")


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gait")
    result = CliRunner().invoke(app, ["gait", "-o", str(out), "--samples", "50"])  # the optimal gait, 50 nodes
    return out, result


def test_default_run_writes_every_output(default_run):
    out, result = default_run
    assert result.exit_code == 0, result.output
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    first = result.output.splitlines()[0]  # the header, printed before the work
    assert first.startswith("lepes gait: built-in stride (OpenSim subject01, right stride) -> ")
    assert first.endswith("; model: exoskeleton alone (as the paper), no wearer; method optimal, 50 nodes")
    assert "optimal control: IPOPT Solve_Succeeded in " in result.output
    assert "samples: 50 ok" in result.output
    assert "model mass 15.80 kg" in result.output
    assert "cadence 97.2 steps/min, stride 1.235 s" in result.output
    assert (out / "gait_torques.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_csv_has_the_id_columns_plus_cycle_pct(default_run):
    out, _ = default_run
    with open(out / "gait.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert header[:4] == ["t", "cycle_pct", "phase", "status"]
    for col in ("tau_l_hip", "grf_r_z", "cop_l_x", "base_x", "q_r_ankle", "qdd_l_knee", "power_r_hip"):
        assert col in header
    assert "motor_tau_l_knee" in header and "elec_power_r_hip" in header
    assert len(rows) == 51
    pct = np.array([float(r[1]) for r in rows[1:]])
    # The knots: the right heel strike at 0, increasing, the last one interval short of 100 (the mesh's phases).
    assert pct[0] == 0.0 and np.all(np.diff(pct) > 0) and 95.0 < pct[-1] < 100.0
    for col in ("qd_base_x", "qdd_base_pitch", "residual_Fx", "residual_Fz", "residual_My"):
        assert col in header
    assert rows[1][2] == "l:toe,r:heel"  # the cycle starts at the right heel strike


def test_sidecar_states_model_units_and_stride(default_run):
    out, _ = default_run
    meta = json.loads((out / "gait.json").read_text())
    assert meta["command"] == "lepes gait"
    assert meta["model"] == "exoskeleton alone (as the paper), no wearer"
    assert meta["units"]["cycle_pct"] == "%" and meta["units"]["tau_l_hip"] == "N m"
    assert 1.2 < meta["stride_length_m"] < 1.6
    assert meta["speed_m_s"] == pytest.approx(meta["stride_length_m"] / meta["stride_time_s"])
    assert meta["model_parameters"]["l_thigh_length"] == pytest.approx(0.419)


# gait.json's keys in order, as written before the run's facts were typed (the names a run writes are a contract).
HEAD_KEYS = ["lepes_version", "command", "inputs", "units", "conventions", "model_parameters", "model", "model_mass_kg"]
TAIL_KEYS = ["summary_units", "summary", "outputs"]
OPTIMAL_KEYS = [
    "stride_time_s", "cadence_steps_per_min", "stride_length_m", "speed_m_s", "samples", "sample_times", "generator",
    "warm_start", "mu", "swing_clearance_m", "max_torque_N_m", "weights", "solver", "tracking_deg",
    "pelvis_tracking_deg", "warm_start_tracking_deg", "tau_difference_max_N_m", "body_weight_N",
    "peak_vertical_force_bw", "peak_horizontal_force_bw", "mean_vertical_force_over_mg",
    "mean_horizontal_force_over_mg", "com_acceleration_range_m_s2", "contact_point_speed_max_m_s",
    "contact_point_acceleration_max_m_s2", "contact_point_height_max_m", "lowest_foot_point_m", "peak_torque_per_kg",
    "interval_error", "active_torque_bounds", "events_pct", "distribution", "base_residual_max_abs", "status_counts",
    "assist_fraction_in_use", "assistance", "motor_ratings", "trunk",
]  # fmt: skip
SOLVER_KEYS = [
    "status", "iterations", "barrier_strategy", "build_time_s", "solve_time_s", "build_cpu_s", "solve_cpu_s", "nodes",
    "scheme", "largest_constraint_violation",
]  # fmt: skip
MEASURED_KEYS = [
    "input", "right_heel_strikes_s", "strides_s", "cycle", "samples", "distribution", "angle_filter_hz", "warnings",
    "base_residual_max_abs", "assist_fraction_in_use", "assistance", "motor_ratings",
]  # fmt: skip


def test_sidecar_keys_are_in_their_order(default_run):
    out, _ = default_run
    meta = json.loads((out / "gait.json").read_text())
    assert list(meta) == [*HEAD_KEYS, *OPTIMAL_KEYS, *TAIL_KEYS]
    assert list(meta["solver"]) == SOLVER_KEYS
    assert list(meta["interval_error"]) == [
        "base_residual_bw", "base_residual_unit", "max_base_residual_bw", "worst_interval", "worst_interval_pct"
    ]  # fmt: skip


def test_summary_work_is_the_integral_of_the_csv_power(default_run):
    out, _ = default_run
    with open(out / "gait.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    p = np.array([float(r["power_r_knee"]) for r in rows])
    t = np.array([float(r["t"]) for r in rows])
    meta = json.loads((out / "gait.json").read_text())
    # The knots are not uniform (knots on the contact events): the periodic trapezoidal weights, built here.
    step = np.diff(np.append(t, t[0] + meta["stride_time_s"]))
    dt = 0.5 * (step + np.roll(step, 1))
    with open(out / "summary.csv", newline="") as fh:
        summ = {(r["joint"], r["phase"]): r for r in csv.DictReader(fh)}
    row = summ[("r_knee", "all")]
    assert float(row["work_pos"]) == pytest.approx(np.sum(np.clip(p, 0, None) * dt), rel=1e-5)
    assert float(row["work_neg"]) == pytest.approx(np.sum(np.clip(p, None, 0) * dt), rel=1e-5)
    taus = np.array([float(r["tau_r_knee"]) for r in rows])
    assert float(row["peak_abs_tau"]) == pytest.approx(np.max(np.abs(taus)), rel=1e-5)
    assert ("r_knee", "l:flat,r:swing") in summ


def test_cadence_changes_speed(tmp_path):
    result = CliRunner().invoke(app, ["gait", "-o", str(tmp_path), "--samples", "40", "--cadence", "120"])
    assert result.exit_code == 0, result.output
    meta = json.loads((tmp_path / "gait.json").read_text())
    assert meta["stride_time_s"] == pytest.approx(1.0)
    assert meta["cadence_steps_per_min"] == pytest.approx(120.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--cadence", "-3"], "lepes: error: --cadence -3: expected 24 to 400 steps/min\n"),
        (["--samples", "5", "--method", "task"], "lepes: error: samples=5: expected an integer from 20 to 100000\n"),
        (["--samples", "5"], "lepes: error: --samples 5: the optimal gait is validated for 20 to 200 nodes\n"),
        (["--nodes", "500"], "lepes: error: --nodes 500: the optimal gait is validated for 20 to 200 nodes\n"),
        (["--cadence", "300"], "lepes: error: --cadence 300: the optimal gait is validated for 70 to 130 steps/min\n"),
        (["--payload", "50"], "lepes: error: --payload 50: the optimal gait is validated for 0 to 20 kg\n"),
        (
            ["--wearer-mass", "30"],
            "lepes: error: --wearer-mass 30: the optimal gait is validated for 50 to 110 kg\n",
        ),
        (
            ["--max-torque", "knee=abc"],
            "lepes: error: --max-torque 'knee=abc': expected a number or name=value pairs in N m\n",
        ),
        (["--grf", "x.mot"], "lepes: error: --grf and --cycle apply to a measured trial: pass --input FILE\n"),
        (["--payload", "-1"], "lepes: error: parameter payload_mass='-1.0': expected a number in [0, 100] [kg]\n"),
    ],
)
def test_bad_options_exit_2_with_one_line(tmp_path, args, message):
    out = tmp_path / "o"
    result = CliRunner().invoke(app, ["gait", "-o", str(out), *args])
    assert result.exit_code == 2
    assert result.stderr == message
    assert not out.exists()


def test_bad_events_file_names_row_and_column(tmp_path):
    ev = tmp_path / "ev.csv"
    ev.write_text("foot,heel_strike,foot_flat,heel_off,toe_off\nl,50,60,x,13\nr,0,10,35,64\n")
    result = CliRunner().invoke(app, ["gait", "-o", str(tmp_path / "o"), "--events", str(ev)])
    assert result.exit_code == 2
    assert f"lepes: error: {ev}, row 2, column 'heel_off': 'x' is not a number [%]" in result.output


@pytest.mark.slow
def test_measured_trial_runs_end_to_end(tmp_path):
    from lepes_dyn.gait.data import data_path

    with (
        as_file(data_path("subject01_walk_IK.mot")) as ik,
        as_file(data_path("subject01_walk_grf.mot")) as grf,
        as_file(data_path("subject01_walk_grf.xml")) as xml,
    ):
        args = ["gait", "--input", str(ik), "--grf", str(grf), "--grf-xml", str(xml), "--wearer-mass", "72.6"]
        result = CliRunner().invoke(app, [*args, "--limits", "warn", "--cycle", "1", "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "stride 1: 0.618-1.852 s" in result.output
    meta = json.loads((tmp_path / "gait.json").read_text())
    assert meta["model"] == "wearer 72.6 kg with the exoskeleton"
    assert list(meta) == [*HEAD_KEYS, *MEASURED_KEYS, *TAIL_KEYS]
    assert meta["cycle"] == 1 and meta["strides_s"][0] == pytest.approx([0.618, 1.852], abs=5e-4)
    with open(tmp_path / "summary.csv", newline="") as fh:
        rows = {r["joint"]: r for r in csv.DictReader(fh) if r["phase"] == "all"}
    # Winter's adult walking peaks (ankle ~1.6, knee ~0.65, hip ~1.0 N m/kg) within a factor of two.
    for joint, ref in (("r_ankle", 1.6), ("r_knee", 0.65), ("r_hip", 1.0)):
        assert ref / 2 < float(rows[joint]["peak_abs_tau_per_kg"]) < 2 * ref, joint
    # And the digitized Grimmer-Seyfarth curves (peaks 1.37, 0.46, 0.86 N m/kg), same factor.
    from lepes_dyn.gait.data import normative_torques

    for joint, (_, ref) in normative_torques().items():
        peak = float(np.max(np.abs(ref)))
        assert peak / 2 < float(rows[f"r_{joint}"]["peak_abs_tau_per_kg"]) < 2 * peak, joint


def test_normative_curves_peak_where_the_source_says():
    from lepes_dyn.gait.data import normative_torques

    peaks = {j: float(np.max(np.abs(v))) for j, (_, v) in normative_torques().items()}
    # lepes_dyn/data/gait/SOURCE.md: peaks 1.37 (ankle), 0.86 (hip), 0.46 (knee) N m/kg.
    assert peaks == pytest.approx({"ankle": 1.37, "hip": 0.86, "knee": 0.46}, abs=0.01)


@pytest.mark.slow
def test_same_trial_as_mot_and_as_csv_gives_the_same_torques(tmp_path):
    """The trial's .mot and a lepes CSV of the same angles and base give the same torques."""
    from lepes_dyn.core.conventions import JOINTS
    from lepes_dyn.gait.data import data_path
    from lepes_dyn.io.opensim import read_kinematics

    with (
        as_file(data_path("subject01_walk_IK.mot")) as ik,
        as_file(data_path("subject01_walk_grf.mot")) as grf,
        as_file(data_path("subject01_walk_grf.xml")) as xml,
    ):
        traj = read_kinematics(ik, need_phase=False)
        csv_path = tmp_path / "trial.csv"
        with open(csv_path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t", "base_x", "base_z", "base_pitch", *(f"q_{j}" for j in JOINTS)])
            for k in range(traj.n):
                w.writerow([repr(float(x)) for x in (traj.t[k], *traj.base[k], *traj.joints[k])])
        common = ["--grf", str(grf), "--grf-xml", str(xml), "--wearer-mass", "72.6", "--limits", "warn"]
        a = CliRunner().invoke(app, ["gait", "--input", str(ik), *common, "-o", str(tmp_path / "a")])
        b = CliRunner().invoke(app, ["gait", "--input", str(csv_path), *common, "-o", str(tmp_path / "b")])
    assert a.exit_code == 0 and b.exit_code == 0, a.output + b.output

    def taus(folder):
        with open(folder / "gait.csv", newline="") as fh:
            return np.array([[float(r[f"tau_{j}"]) for j in JOINTS] for r in csv.DictReader(fh)])

    assert np.max(np.abs(taus(tmp_path / "a") - taus(tmp_path / "b"))) < 1e-6


def test_a_walk_beyond_the_torque_bound_fails_with_one_line_and_no_output(tmp_path, monkeypatch):
    """Our failure, not the user's: exit code 1, IPOPT's status and the likely cause, nothing written."""
    import dataclasses

    from lepes_dyn.pipelines.gait import optimal as gait_optimal

    real = gait_optimal.ocp_options
    # IPOPT would iterate to its limit of 500; 40 iterations reach the same verdict sooner.
    monkeypatch.setattr(gait_optimal, "ocp_options", lambda *a: dataclasses.replace(real(*a), max_iter=40))
    out = tmp_path / "o"
    result = CliRunner().invoke(app, ["gait", "-o", str(out), "--payload", "20", "--max-torque", "5"])
    assert result.exit_code == 1
    assert result.stderr.startswith("lepes: error: the optimal gait did not solve (IPOPT: ")
    # The cause claims no more than is known: an iteration limit is said as such, the bound it sits on as a fact.
    assert "IPOPT stopped before converging (" in result.stderr or "Infeasible" in result.stderr
    assert "--max-torque" in result.stderr
    assert result.stderr.count("\n") == 1
    assert not out.exists()


def test_samples_without_contact_forces_leave_grf_mot_out_and_say_so(tmp_path):
    """``--method task --distribution qp``: the QP finds no forces at some samples of the kinematic gait (beyond
    friction, a CoP off the sole). Their rows in gait.csv have empty forces and an ``infeasible`` status; OpenSim's
    ExternalLoads cannot hold them, so grf.mot and grf.xml are not written (an earlier run's copies go too), in
    words on stderr and in the sidecar; the rest of the set is complete. It exited 1 with "internal error" before.
    The default distribution of the same gait has forces everywhere and writes both files."""
    out = tmp_path / "g"
    base = ["gait", "--method", "task", "-o", str(out), "--quiet"]
    plain = CliRunner().invoke(app, base)
    assert plain.exit_code == 0, plain.output
    assert (out / "grf.mot").exists() and (out / "grf.xml").exists()  # the earlier run's files
    res = CliRunner().invoke(app, [*base, "--distribution", "qp"])
    assert res.exit_code == 0, res.output
    with (out / "gait.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    no_force = [r for r in rows if r["grf_l_z"] in ("", "nan") or r["grf_r_z"] in ("", "nan")]
    assert no_force and all(r["status"].startswith("infeasible") for r in no_force)
    assert sum(r["status"].startswith("infeasible") for r in rows) == len(no_force)
    why = f"grf.mot and grf.xml not written: {len(no_force)} of {len(rows)} samples have no contact forces"
    said = [ln for ln in res.stderr.splitlines() if "grf.mot" in ln]
    assert len(said) == 1 and said[0].startswith(f"lepes: warning: {why}"), res.stderr
    assert not (out / "grf.mot").exists() and not (out / "grf.xml").exists()
    assert sorted(p.name for p in out.iterdir()) == sorted([*OUTPUTS, "gait.mot"])
    meta = json.loads((out / "gait.json").read_text())
    assert meta["opensim_files_not_written"]["files"] == ["grf.mot", "grf.xml"]
    assert meta["opensim_files_not_written"]["why"].startswith(why)


def test_knots_below_the_ground_are_warned_with_the_files_own_count(tmp_path):
    """At 30 nodes the stance rows' alternating mode takes points in contact more than 1 mm below the ground
    (docs/gait.md, Limitations): stderr says how many knots are check:ground, as many as gait.csv's status
    column holds, and the contact height gait.json reports; the default run (above) says nothing of it."""
    res = CliRunner().invoke(app, ["gait", "-o", str(tmp_path / "g"), "--nodes", "30", "-q"])
    assert res.exit_code == 0, res.output
    with open(tmp_path / "g" / "gait.csv") as fh:
        status = [row["status"] for row in csv.DictReader(fh)]
    bad = sum("ground" in s.removeprefix("check:").split("+") for s in status)
    height = json.loads((tmp_path / "g" / "gait.json").read_text())["contact_point_height_max_m"]
    said = [ln for ln in res.stderr.splitlines() if "check:ground" in ln]
    assert bad > 0 and height > 1e-3  # the case shows the mode (else the test would test nothing)
    assert len(said) == 1 and said[0].startswith(f"lepes: warning: {bad} of 30 knots are check:ground ("), said
    assert f"at most {1000 * height:.2f} mm off the ground: the stance rows hold the contact velocity" in said[0]


def test_the_default_run_has_no_ground_warning(default_run):
    _, result = default_run
    assert "check:ground" not in result.stderr
