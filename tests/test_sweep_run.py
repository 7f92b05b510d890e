"""lepes sweep run: the cases equal single `lepes gait` runs; failures are rows; resumable; Dask gives the same table.

The gait cases use the quickest settings of the built-in generator (task method, 40 samples,
6 harmonics): well under a second each.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import polars as pl
import pytest
import yaml
from lepes_cli.main import app
from typer.testing import CliRunner

from lepes_dyn.core.conventions import JOINTS, MOTORED_JOINTS
from lepes_dyn.pipelines.sweep import case as sweep_case
from lepes_dyn.pipelines.sweep.executors import open_executor
from lepes_dyn.pipelines.sweep.run import run_sweep
from lepes_dyn.pipelines.sweep.spec import parse_spec

ROOT = Path(__file__).parent.parent
FAST = {"method": "task", "samples": 40, "harmonics": 6}
GRID = {"fixed": FAST, "axes": {"cadence": [90, 105], "payload": [0, 10], "knee_gear_ratio": [80, 120]}}
TIMING = ["time_s", "cpu_s", "host", "worker_pid"]
runner = CliRunner()


def _spec(tmp_path: Path, data: dict, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "cli")])}


@pytest.fixture(scope="module")
def identity():
    """The code identity of the keys, once for the module (a commit made while the tests run changes it)."""
    from lepes_dyn.pipelines.sweep.store import code_identity

    return code_identity()


@pytest.fixture(scope="module")
def grid_run(tmp_path_factory, identity):
    """The 8-case grid on 2 local workers."""
    tmp = tmp_path_factory.mktemp("grid")
    spec = parse_spec(GRID, tmp / "spec.yaml")
    with open_executor(workers=2) as (executor, description, slots):
        result = run_sweep(spec, tmp / "out", executor, slots, description, identity=identity)
    return tmp / "out", result


def test_grid_equals_the_eight_single_lepes_gait_runs(grid_run, tmp_path):
    out, result = grid_run
    assert (result.total, result.computed, result.failed, result.lost) == (8, 8, 0, 0)
    table = pl.read_parquet(out / "results.parquet")
    assert table.height == 8 and set(table["status"]) == {"ok"}
    assert pl.read_csv(out / "results.csv").height == 8
    for row in table.iter_rows(named=True):
        folder = tmp_path / row["key"]
        args = ["gait", "-o", str(folder), "--cadence", str(row["cadence"]), "--payload", str(row["payload"])]
        args += ["--set", f"knee_gear_ratio={row['knee_gear_ratio']}", "--method", "task"]
        res = runner.invoke(app, [*args, "--samples", "40", "--harmonics", "6"])
        assert res.exit_code == 0, res.output
        side = json.loads((folder / "gait.json").read_text())
        summary = {r["joint"]: r for r in side["summary"] if r["phase"] == "all"}
        for joint in JOINTS:
            for k in ("peak_abs_tau", "rms_tau", "peak_abs_power", "work_pos", "work_neg"):
                assert row[f"{k}_{joint}"] == pytest.approx(summary[joint][k], abs=1e-9), (k, joint)
        for joint in MOTORED_JOINTS:
            for k in ("peak_abs_motor_tau", "rms_motor_tau", "peak_abs_motor_speed"):
                assert row[f"{k}_{joint}"] == pytest.approx(summary[joint][k], abs=1e-9), (k, joint)
        _assert_ratings_equal(row, side)
        # energy per stride from the CSV's electrical power (10 significant digits): P > 0 only, T/N per sample
        with open(folder / "gait.csv") as fh:
            rows = list(csv.DictReader(fh))
        dt = float(rows[1]["t"]) - float(rows[0]["t"])
        power = np.array([[float(r[f"elec_power_{j}"]) for j in MOTORED_JOINTS] for r in rows])
        energy = float(np.clip(power, 0, None).sum() * dt)
        assert row["elec_energy_per_stride_J"] == pytest.approx(energy, rel=1e-8)
        per_km = energy / side["stride_length_m"] * 1000.0 / 3600.0  # [Wh/km] from the single run's CSV
        assert row["elec_energy_per_km_Wh"] == pytest.approx(per_km, rel=1e-8)


def _assert_ratings_equal(row: dict, side: dict, rel: float = 1e-9) -> None:
    """Every rating margin of the row equals the sidecar's motor_ratings of the same `lepes gait` run (to ``rel``)."""
    ratings = side["motor_ratings"]
    margins = []
    for joint, checks in ratings["checks"].items():
        for c in checks:
            got = row[f"margin_{c['key']}_{joint}"]  # not rated: NaN in a case, an empty cell (None) in the table
            assert (got is None or got != got) == (c["margin"] is None), (c, joint)
            if c["margin"] is not None:
                assert got == pytest.approx(c["margin"], rel=rel), (c, joint)
            margins += [] if c["margin"] is None else [c["margin"]]
    assert row["worst_rating_margin"] == pytest.approx(min(margins), rel=rel)
    assert row["rating_violations"] == "; ".join(ratings["violations"])


def test_catalogue_motor_and_gear_axes_equal_lepes_gait_motor_gear(tmp_path):
    from lepes_dyn.sizing.catalogue import gear, motor

    data = {"fixed": FAST | {"cadence": 100}, "axes": {"motor": ["EC90flat-260W-48V", "knee=EC45flat-70W-48V"]}}
    data["axes"]["gear"] = ["CSG-20-100"]
    for i, inputs in enumerate(parse_spec(data, tmp_path / "spec.yaml").cases()):
        row = sweep_case.run_case(inputs)
        assert row["status"] == "ok", row["error"]
        motors = ["--motor", f"hip={inputs['motor']}", "--motor", f"knee={inputs['motor']}"]
        if "=" in inputs["motor"]:
            motors = ["--motor", inputs["motor"]]
        args = ["gait", "-o", str(tmp_path / str(i)), "--cadence", "100", "--method", "task", "--samples", "40"]
        res = runner.invoke(
            app, [*args, "--harmonics", "6", *motors, "--gear", "hip=CSG-20-100", "--gear", "knee=CSG-20-100"]
        )
        assert res.exit_code == 0, res.output
        side = json.loads((tmp_path / str(i) / "gait.json").read_text())
        summary = {r["joint"]: r for r in side["summary"] if r["phase"] == "all"}
        for joint in MOTORED_JOINTS:  # the catalogue's rotor inertia and ratio reach the dynamics: compare all
            assert row[f"peak_abs_motor_tau_{joint}"] == pytest.approx(summary[joint]["peak_abs_motor_tau"], abs=1e-9)
            assert row[f"peak_abs_tau_{joint}"] == pytest.approx(summary[joint]["peak_abs_tau"], abs=1e-9)
        _assert_ratings_equal(row, side)
    cases = parse_spec(data, tmp_path / "spec.yaml").cases()
    both = 4 * (motor("EC90flat-260W-48V").mass + gear("CSG-20-100").mass)
    assert sweep_case.drive_mass(cases[0], sweep_case.case_params(cases[0])) == pytest.approx(both, rel=1e-12)
    # the knee's EC 45 flat has no public mass: the sum is unknown, not the model's 0.9 kg default
    assert motor("EC45flat-70W-48V").mass is None
    assert np.isnan(sweep_case.drive_mass(cases[1], sweep_case.case_params(cases[1])))
    plain = {"cadence": 100.0}
    assert sweep_case.drive_mass(plain, sweep_case.case_params(plain)) == pytest.approx(4 * 0.9, rel=1e-12)


def test_rerun_reuses_every_case(grid_run, identity):
    out, _ = grid_run
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()}
    spec = parse_spec(GRID, out.parent / "spec.yaml")
    with open_executor(workers=1) as (executor, description, slots):
        again = run_sweep(spec, out, executor, slots, description, identity=identity)
    assert (again.reused, again.computed) == (8, 0)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").iterdir()} == before


def test_a_failing_case_is_a_row_and_the_others_finish(tmp_path):
    # hip_min_angle 0.9 with hip_max_angle 0.8 is a bad pair; each value alone is valid
    data = {"fixed": FAST, "axes": {"hip_min_angle": [-0.6, 0.9], "hip_max_angle": [0.8, 2.0]}}
    spec = parse_spec(data, tmp_path / "spec.yaml")
    with open_executor(workers=2) as (executor, description, slots):
        result = run_sweep(spec, tmp_path / "out", executor, slots, description)
    table = pl.read_parquet(tmp_path / "out" / "results.parquet")
    assert (result.total, result.failed) == (4, 1)
    bad = table.filter(pl.col("status") == "error")
    assert bad.select("hip_min_angle", "hip_max_angle").row(0) == (0.9, 0.8)
    assert "parameter l_hip_min_angle=0.9: expected a number below l_hip_max_angle=0.8 [rad]" in bad["error"][0]
    assert bad["peak_abs_tau_r_knee"][0] is None
    good = table.filter(pl.col("status") == "ok")
    assert good.height == 3 and good["peak_abs_tau_r_knee"].is_not_null().all()
    assert (good["error"] == "").all()


def test_a_bug_in_a_case_is_an_error_row_with_its_traceback(monkeypatch):
    def broken(run, extras):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(sweep_case, "STEPS", (broken,))
    record = sweep_case.run_case(FAST | {"cadence": 100.0})
    assert record["status"] == "error"
    assert record["error"] == "internal error ZeroDivisionError: a bug"
    assert "ZeroDivisionError" in record["traceback"] and record["time_s"] > 0 and record["cpu_s"] > 0


def _cases(folder: Path) -> set[str]:
    return {p.name for p in (folder / "cases").glob("*.json")} if (folder / "cases").exists() else set()


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_sweep_reruns_only_the_missing_cases(tmp_path, sig):
    psutil = pytest.importorskip("psutil")
    data = {"fixed": FAST, "axes": {"cadence": [85, 90, 95, 100, 105, 110], "payload": [0, 10]}}
    spec_path = _spec(tmp_path, data)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "lepes_cli.main", "sweep", "run", str(spec_path), "-o", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(_cases(out)) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, proc.communicate()
    children = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143
        assert err.strip().splitlines() == [
            f"lepes: terminated; finished cases are kept in {out}/cases; run again to continue"
        ]
    else:
        assert proc.returncode == -signal.SIGKILL
    _, alive = psutil.wait_procs(children, timeout=10)  # the workers follow their parent
    assert not alive
    kept = _cases(out)
    assert 3 <= len(kept) < 12
    assert not (out / "results.parquet").exists()  # the table is written only by a finished run
    assert not [p for p in (out / "cases").iterdir() if not p.name.endswith(".json")]  # no half-written case
    before = {n: (out / "cases" / n).stat().st_mtime_ns for n in kept}
    spec = parse_spec(data, spec_path)
    with open_executor(workers=1) as (executor, description, slots):
        result = run_sweep(spec, out, executor, slots, description)  # the lock died with the killed run
    assert (result.reused, result.computed, result.failed) == (len(kept), 12 - len(kept), 0)
    assert {n: (out / "cases" / n).stat().st_mtime_ns for n in kept} == before
    assert pl.read_parquet(out / "results.parquet").height == 12


def test_the_same_spec_on_a_dask_local_cluster_gives_the_identical_table(grid_run, identity, tmp_path):
    distributed = pytest.importorskip("distributed")
    out, _ = grid_run
    spec = parse_spec(GRID, tmp_path / "spec.yaml")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc,
        open_executor(scheduler=lc.scheduler_address) as (executor, description, slots),
    ):
        result = run_sweep(spec, tmp_path / "dask", executor, slots, description, identity=identity)
        # and through the command line, as a user points it at a cluster
        args = ["sweep", "run", str(_spec(tmp_path, GRID)), "-o", str(tmp_path / "cli"), "--scheduler"]
        res = runner.invoke(app, [*args, lc.scheduler_address])
    assert res.exit_code == 0, res.output
    assert f"8 computed, 0 failed) on Dask scheduler {lc.scheduler_address} (2 worker threads)" in res.output
    assert pl.read_csv(tmp_path / "cli" / "results.csv").drop(TIMING).height == 8
    assert description.startswith("Dask scheduler tcp://") and slots == 2
    assert (result.total, result.computed, result.failed, result.lost) == (8, 8, 0, 0)
    local = pl.read_parquet(out / "results.parquet").drop(TIMING).sort("key")
    dask = pl.read_parquet(tmp_path / "dask" / "results.parquet").drop(TIMING).sort("key")
    assert dask.equals(local)
    pids = pl.read_parquet(tmp_path / "dask" / "results.parquet")["worker_pid"].unique()
    assert len(pids) == 2  # both workers took cases


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    ("data", "extra", "expected"),
    [
        ({"axes": {"cadance": [90]}}, [], "axes.cadance: unknown axis (did you mean cadence?)"),
        ({"axes": {"payload": []}}, [], "axes.payload: empty range (an empty list of values)"),
        (["cadence", "payload"], [], "expected a mapping (sampler, axes, ...), got list"),
        ({"sampler": "random", "axes": {"cadence": [90]}}, [], "sampler='random': expected grid or lhs"),
        (GRID, ["--scheduler", "tcp://127.0.0.1:{port}"], "--scheduler tcp://127.0.0.1:{port}: cannot connect"),
        (GRID, ["--scheduler", "127.0.0.1"], "--scheduler '127.0.0.1': expected tcp://HOST:PORT"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, data, extra, expected):
    port = _free_port()
    spec_path = _spec(tmp_path, data)
    out = tmp_path / "out"
    start = time.monotonic()
    res = runner.invoke(app, ["sweep", "run", str(spec_path), "-o", str(out), *[e.format(port=port) for e in extra]])
    assert time.monotonic() - start < 5.0
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lepes: error: ") and expected.format(port=port) in lines[0]
    assert not out.exists()


def test_a_second_concurrent_run_fails_at_once(grid_run):
    from lepes_dyn.pipelines.sweep.store import SweepLock

    out, _ = grid_run
    with SweepLock(out):
        start = time.monotonic()
        res = runner.invoke(app, ["sweep", "run", str(_spec(out.parent, GRID)), "-o", str(out), "--workers", "1"])
    assert time.monotonic() - start < 5.0
    assert res.exit_code == 2
    assert res.output.strip() == (
        f"lepes: error: {out}: another lepes sweep run (pid {os.getpid()}) is using this folder; "
        "wait for it or choose another -o"
    )


def test_report_writes_a_png_per_output_and_the_pareto_front(grid_run, tmp_path):
    out, _ = grid_run
    chosen = ["--outputs", "peak_abs_motor_tau_r_knee", "--outputs", "elec_energy_per_km*"]
    res = runner.invoke(app, ["sweep", "report", str(out), "-o", str(tmp_path / "rep"), *chosen])
    assert res.exit_code == 0, res.output
    pngs = sorted(p.name for p in (tmp_path / "rep").glob("*.png"))
    # no pareto field and scenario axes (cadence, payload): pareto.png is the designs' front (knee_gear_ratio)
    assert pngs == ["elec_energy_per_km_Wh.png", "pareto.png", "peak_abs_motor_tau_r_knee.png"]
    front = pl.read_csv(tmp_path / "rep" / "pareto.csv")
    table = pl.read_parquet(out / "results.parquet")
    # the default front with the rating outputs: drive mass (min) against the worst rating margin (max), each
    # design at its worst scenario
    assert front.columns == ["design", "knee_gear_ratio", "drive_mass_kg", "worst_rating_margin"]
    worst = {}
    for row in table.iter_rows(named=True):
        x, y = worst.get(row["knee_gear_ratio"], (-np.inf, np.inf))
        worst[row["knee_gear_ratio"]] = (max(x, row["drive_mass_kg"]), min(y, row["worst_rating_margin"]))
    # independently: a design is on the front when no other is at least as good in both and better in one
    on_front = {
        r
        for r, (x, y) in worst.items()
        if not any(x2 <= x and y2 >= y and (x2 < x or y2 > y) for r2, (x2, y2) in worst.items() if r2 != r)
    }
    assert set(front["knee_gear_ratio"]) == on_front and on_front
    for row in front.iter_rows(named=True):
        assert (row["drive_mass_kg"], row["worst_rating_margin"]) == worst[row["knee_gear_ratio"]]


def _thread_env() -> dict:
    import numpy  # noqa: F401  (loaded in the worker as a case would)

    return {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


def test_local_workers_run_one_blas_thread_each_and_the_parent_keeps_its_environment():
    before = os.environ.get("OPENBLAS_NUM_THREADS")
    with open_executor(workers=1) as (executor, _, _):
        assert executor.submit(_thread_env).result(timeout=120) == dict.fromkeys(_thread_env(), "1")
    assert os.environ.get("OPENBLAS_NUM_THREADS") == before


def _single_run_matches(row: dict, args: list[str], folder: Path, tol: float = 1e-9) -> dict:
    """Run `lepes gait ARGS` (writing into folder) and check the row's joint peaks and RMS against its sidecar
    (to ``tol`` [N m])."""
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    side = json.loads((folder / "gait.json").read_text())
    summary = {r["joint"]: r for r in side["summary"] if r["phase"] == "all"}
    for joint in JOINTS:
        assert row[f"peak_abs_tau_{joint}"] == pytest.approx(summary[joint]["peak_abs_tau"], abs=tol)
        assert row[f"rms_tau_{joint}"] == pytest.approx(summary[joint]["rms_tau"], abs=tol)
    return side


def test_a_measured_trial_case_equals_lepes_gait_input(tmp_path):
    from lepes_dyn.pipelines.sweep.run import plan

    trial = ROOT / "tests" / "data" / "opensim"
    files = {"mot": "subject01_walk_IK.mot", "grf": "subject01_walk_grf.mot", "xml": "subject01_walk_grf.xml"}
    data = {
        "fixed": {"wearer_mass": 72.6, "no_exo": True, "thigh_length": 0.454, "shank_length": 0.425},
        "axes": {"trial": [{**files, "cycle": 1, "speed": 1.3, "limits": "warn"}]},
    }
    (task,) = plan(parse_spec(data, trial / "spec.yaml"), {"lepes_version": "x", "commit": None})
    row = sweep_case.run_case(task["inputs"], task["files"])  # the files travel as bytes, as to a worker
    assert row["status"] == "ok", row["error"]
    args = ["gait", "--input", str(trial / files["mot"]), "--grf", str(trial / files["grf"])]
    args += ["--grf-xml", str(trial / files["xml"]), "--wearer-mass", "72.6", "--no-exo", "--cycle", "1"]
    args += ["--limits", "warn", "--set", "thigh_length=0.454", "--set", "shank_length=0.425", "-o", str(tmp_path)]
    side = _single_run_matches(row, args, tmp_path)
    lo, hi = side["strides_s"][0]
    assert row["stride_time_s"] == pytest.approx(hi - lo, abs=0.02)  # trapezoid over the samples inside the stride
    assert row["elec_energy_per_km_Wh"] == pytest.approx(
        row["elec_energy_per_stride_J"] / (1.3 * row["stride_time_s"]) * 1000.0 / 3600.0, rel=1e-12
    )


@pytest.mark.parametrize(
    "change",
    [
        {"lepes_version": "0.0.0.other"},
        {"code_sha256": "0" * 64},  # one edited file of the package, same version
        {"numpy": "1.0.0"},
        {"code_sha256": None},  # a side without a code hash is no wildcard (the old commit check let it through)
    ],
)
def test_a_worker_with_other_code_refuses_the_case_and_nothing_is_stored(tmp_path, identity, change):
    spec = parse_spec({"fixed": FAST, "axes": {"cadence": [95, 100]}}, tmp_path / "spec.yaml")
    other = {k: v for k, v in {**identity, **change}.items() if v is not None}
    with open_executor(workers=1) as (executor, description, slots):
        result = run_sweep(spec, tmp_path / "out", executor, slots, description, identity=other)
    assert (result.total, result.computed, result.lost) == (2, 0, 2)
    (field,) = change
    assert all("worker failed: WorkerMismatchError: worker runs other code: " + field in e for e in result.errors), (
        result.errors
    )
    assert _cases(tmp_path / "out") == set()  # a rerun with matching code computes them


def test_something_that_is_not_a_dask_scheduler_is_one_line(tmp_path):
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)

    def refuse_politely() -> None:  # accepts, says something that is not Dask's protocol, hangs up
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
            conn.close()

    threading.Thread(target=refuse_politely, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    start = time.monotonic()
    try:
        res = runner.invoke(
            app, ["sweep", "run", str(_spec(tmp_path, GRID)), "-o", str(tmp_path / "o"), "--scheduler", address]
        )
    finally:
        server.close()
    assert time.monotonic() - start < 12.0  # at most the 10 s connect timeout
    assert res.exit_code == 2
    (line,) = res.output.strip().splitlines()
    assert line.startswith(f"lepes: error: --scheduler {address}: no Dask scheduler answered (")
    assert not (tmp_path / "o").exists()


def test_an_optimal_gait_case_equals_lepes_gait_method_optimal(tmp_path):
    """A case solves the reusable NLP (its numbers as parameters, ``OCPOptions.reuse``), ``lepes gait`` the NLP
    of its constants: the same problem, converged to IPOPT's tol 1e-9 on the scaled problem each, so they agree
    to 1e-5 N m (a millionth of the exoskeleton's torque scale M g 0.1 m, about 30 N m), not bit for bit."""
    inputs = {"nodes": 20, "cadence": 100.0}  # method optimal: lepes gait's default
    row = sweep_case.run_case(inputs)
    assert row["status"] == "ok", row["error"]
    args = ["gait", "-o", str(tmp_path), "--nodes", "20", "--cadence", "100"]
    side = _single_run_matches(row, args, tmp_path, tol=1e-5)
    assert row["solver_status"] == side["solver"]["status"] == "Solve_Succeeded"
    assert row["n_samples"] == 20
    _assert_ratings_equal(row, side, rel=1e-6)


def test_optimal_cases_give_the_same_table_whichever_worker_solved_what_before(tmp_path, identity):
    """Optimal-gait cases reuse a worker's IPOPT solver across cases of one structure (``OCPOptions.reuse``):
    one worker runs all four cases on one solver, two workers each build their own and take the cases in
    whatever order they free up, one worker takes them in the reverse order (the axes' values reversed), and a
    resume recomputes two lost cases in a new worker.
    The tables are identical to the last bit: a reused solver gives what a fresh one gives
    (tests/test_ocp_reuse.py)."""
    axes = {"cadence": [100, 110], "payload": [0, 10]}
    runs = {"one": (1, axes), "two": (2, axes), "reversed": (1, {k: v[::-1] for k, v in axes.items()})}
    tables = {}
    for name, (workers, order) in runs.items():
        data = {"fixed": {"method": "optimal", "nodes": 20}, "axes": order}
        with open_executor(workers=workers) as (executor, description, slots):
            result = run_sweep(parse_spec(data, tmp_path / "spec.yaml"), tmp_path / name, executor, slots,
                               description, identity=identity)  # fmt: skip
        assert (result.total, result.computed, result.failed) == (4, 4, 0)
        timing = [*TIMING, "solver_time_s"]  # the wall times; everything else must match
        tables[name] = pl.read_parquet(tmp_path / name / "results.parquet").drop(timing).sort("key")
    assert tables["one"]["solver_status"].to_list() == ["Solve_Succeeded"] * 4
    assert tables["two"].equals(tables["one"])
    assert tables["reversed"].equals(tables["one"])
    # a resume: two cases lost, recomputed by a new worker whose solver the first of them builds
    lost = sorted(_cases(tmp_path / "one"))[:2]
    for name in lost:
        (tmp_path / "one" / "cases" / name).unlink()
    data = {"fixed": {"method": "optimal", "nodes": 20}, "axes": axes}
    with open_executor(workers=1) as (executor, description, slots):
        result = run_sweep(parse_spec(data, tmp_path / "spec.yaml"), tmp_path / "one", executor, slots,
                           description, identity=identity)  # fmt: skip
    assert (result.total, result.computed) == (4, 2)
    resumed = pl.read_parquet(tmp_path / "one" / "results.parquet").drop([*TIMING, "solver_time_s"]).sort("key")
    assert resumed.equals(tables["one"])
