"""Benchmark: `lepes sweep` throughput, cases per minute, on 1 and 2 local workers and a 2-worker Dask LocalCluster.

Run ``make bench`` (or ``.venv/bin/python bench/bench_sweep.py [--cases N] [--real-cases M] [--only tiny|real]``).
Two workloads, each on the three executors:

- ``tiny``: N built-in gait cases of the task-space generator (S samples per cycle, about 70 ms
  each; cadence x payload x knee gear ratio): the sweep's own cost per case shows most here
  (several cases go to one executor task: the default N = 128 lets that reach its steady state).
- ``real``: M cases of the default optimal-control gait (``lepes gait``'s default, a few seconds
  each; cadence x payload), what a design sweep runs.

- ``optimal``: ``examples/sweep_optimal.yaml`` (24 optimal-gait cases: cadence 4 x payload 3 x wearer
  {none, 75 kg}) as a user runs it, ``lepes sweep run ... --workers 2`` in a subprocess, once with this
  checkout's code and once with a baseline commit's (``--baseline REF``, default the commit this work
  started from; its ``lepes_dyn`` and ``cli`` extracted with ``git archive``), both at the same time so
  that both see the same load. CPU per case: the user + system time of the sweep process and its workers
  (``wait4``) over the 24 cases, so the NLP builds, the workers' start-up and the parent are all counted; the mean
  ``cpu_s`` inside a case (NLP build and solve). Goal (issue 27): this checkout's CPU per case <= 0.40 of the
  baseline's in the same run. Both run the example's cases with the outputs both codes name (the baseline
  predates the Wh columns); every case computes all its outputs either way.

Each timed sweep runs into a fresh folder after a warm-up sweep of other cases on the same
executor, so the workers' start-up (spawn, imports, first model build) is not counted: the figure
is the steady-state rate a long sweep sees. Reported per run: wall time, cases per minute, the
mean wall and CPU time a worker spent inside a case (``time_s``, ``cpu_s`` of the rows), the per-case scheduling
overhead ``wall * slots / N - mean case time``, the CPU time per case of the workers and of this
process (scheduler, nannies and client for Dask; read from /proc and getrusage), and the load
average before and after. Goals (issue 16): >= 1.8x from 1 to 2 local workers on a 2-core
machine; the Dask path's per-case time <= 10 % above the process pool's. On a loaded machine the
wall-clock ratios measure the other processes too; the CPU-time ratios do not (printed beside).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "cli")]

from lepes_dyn.pipelines.sweep.executors import open_executor  # noqa: E402
from lepes_dyn.pipelines.sweep.run import run_sweep  # noqa: E402
from lepes_dyn.pipelines.sweep.spec import parse_spec  # noqa: E402

_TICK = os.sysconf("SC_CLK_TCK")


def _spec(workload: str, n: int, samples: int, offset: float, folder: Path):
    """About n cases (cadences from ``offset``, so warm-up and timed cases have different keys)."""
    if workload == "tiny":
        fixed = {"method": "task", "samples": samples, "harmonics": 6}
        axes = {"cadence": [offset + 2.0 * i for i in range(max(1, n // 16))], "payload": [0, 5, 10, 15]}
        axes["knee_gear_ratio"] = [80, 100, 120, 140]
    else:  # the default optimal gait, as `lepes gait` with no --method
        fixed = {}
        axes = {"cadence": [offset + 3.0 * i for i in range(max(1, n // 2))], "payload": [0, 10]}
    return parse_spec({"fixed": fixed, "axes": axes}, folder / "spec.yaml")


def _cpu_of(pids: list[int]) -> float:
    """User + system CPU time [s] of the processes (the sweep's workers) so far."""
    total = 0.0
    for pid in pids:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        total += (int(fields[11]) + int(fields[12])) / _TICK
    return total


def _self_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _worker_pids(executor) -> list[int]:
    client = getattr(executor, "_client", None)
    if client is not None:  # Dask's ClientExecutor
        return list(client.run(os.getpid).values())
    return list(executor._processes)  # ProcessPoolExecutor (its workers are started by now: after the warm-up)


def _timed(executor, slots: int, description: str, workload: str, n: int, warm: int, samples: int, folder: Path):
    run_sweep(_spec(workload, warm, samples, 131.0, folder), folder / "warm", executor, slots, description)
    spec = _spec(workload, n, samples, 86.0, folder)
    pids = _worker_pids(executor)
    load0, cpu0, self0 = os.getloadavg()[0], _cpu_of(pids), _self_cpu()
    start = time.perf_counter()
    result = run_sweep(spec, folder / "timed", executor, slots, description)
    wall = time.perf_counter() - start
    worker_cpu, self_cpu = _cpu_of(pids) - cpu0, _self_cpu() - self0
    import polars as pl

    table = pl.read_parquet(folder / "timed" / "results.parquet")
    case = float(table["time_s"].mean())
    assert result.computed == table.height and result.failed == 0, result.errors
    assert set(table["worker_pid"]) <= set(pids), "a case ran on a worker started after the warm-up"
    return {
        "workload": workload,
        "executor": description,
        "cases": table.height,
        "wall_s": wall,
        "cases_per_min": table.height / wall * 60.0,
        "mean_case_s": case,
        "mean_case_cpu_s": float(table["cpu_s"].mean()),
        "overhead_per_case_s": wall * slots / table.height - case,
        "overhead_pct_of_case": 100.0 * (wall * slots / table.height - case) / case,
        "worker_cpu_per_case_s": worker_cpu / table.height,
        "parent_cpu_per_case_s": self_cpu / table.height,
        "cpu_per_case_s": (worker_cpu + self_cpu) / table.height,
        "load_avg_1min": [load0, os.getloadavg()[0]],
    }


def _workload(workload: str, n: int, warm_per_slot: int, samples: int, tmp: Path) -> dict:
    runs = {}
    for workers in (1, 2):
        with open_executor(workers=workers) as (ex, desc, slots):
            folder = tmp / f"{workload}_l{workers}"
            runs[f"local_{workers}"] = _timed(ex, slots, desc, workload, n, warm_per_slot * slots, samples, folder)
        print(json.dumps(runs[f"local_{workers}"]), flush=True)
    from distributed import LocalCluster

    # a cluster as a user starts one: Dask's defaults (nanny environment, profiler), 1 thread per worker
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster, open_executor(scheduler=cluster.scheduler_address) as (ex, desc, slots):
        runs["dask_2"] = _timed(ex, slots, desc, workload, n, warm_per_slot * slots, samples, tmp / f"{workload}_d")
    print(json.dumps(runs["dask_2"]), flush=True)
    one, two, dask = runs["local_1"], runs["local_2"], runs["dask_2"]
    return {
        "runs": runs,
        "speedup_1_to_2_workers": two["cases_per_min"] / one["cases_per_min"],
        "dask_overhead_vs_pool_pct": 100.0 * (two["cases_per_min"] / dask["cases_per_min"] - 1.0),
        # what the wall-clock ratios would be with the cores free: the CPU each case costs, all processes counted
        "cpu_speedup_bound_1_to_2_workers": 2.0 * one["cpu_per_case_s"] / two["cpu_per_case_s"],
        "dask_cpu_overhead_vs_pool_pct": 100.0 * (dask["cpu_per_case_s"] / two["cpu_per_case_s"] - 1.0),
        "dask_case_time_vs_pool_pct": 100.0 * (dask["mean_case_s"] / two["mean_case_s"] - 1.0),
        "dask_case_cpu_vs_pool_pct": 100.0 * (dask["mean_case_cpu_s"] / two["mean_case_cpu_s"] - 1.0),
    }


def _line(name: str, doc: dict) -> str:
    r = doc["runs"]
    loads = [x for run in r.values() for x in run["load_avg_1min"]]
    return (
        f"{name}: 1 worker {r['local_1']['cases_per_min']:.0f}, 2 workers {r['local_2']['cases_per_min']:.0f}, "
        f"Dask 2 workers {r['dask_2']['cases_per_min']:.0f} cases/min; speed-up {doc['speedup_1_to_2_workers']:.2f}x "
        f"(CPU-time bound {doc['cpu_speedup_bound_1_to_2_workers']:.2f}x); "
        f"Dask {doc['dask_overhead_vs_pool_pct']:+.1f} % per case against the pool "
        f"(CPU time {doc['dask_cpu_overhead_vs_pool_pct']:+.1f} %; inside a case: wall "
        f"{doc['dask_case_time_vs_pool_pct']:+.1f} %, CPU {doc['dask_case_cpu_vs_pool_pct']:+.1f} %); "
        f"mean case {r['local_1']['mean_case_s']:.3f} s; "
        f"load {min(loads):.1f}-{max(loads):.1f}"
    )


BASELINE = "f460115"
"""The commit the optimal-gait cost per case is compared with (main when issue 27's work started)."""


def _optimal_start(ref: str | None, tmp: Path) -> dict:
    """Start examples/sweep_optimal.yaml in a subprocess on 2 local workers, with this checkout's code or ``ref``'s."""
    import subprocess

    code = ROOT
    if ref is not None:
        code = tmp / f"code-{ref}"
        code.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "lepes_dyn", "cli", "model"],
                                 capture_output=True, check=True).stdout  # fmt: skip
        subprocess.run(["tar", "-x", "-C", str(code)], input=archive, check=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(code), str(code / "cli")])}
    out = tmp / f"optimal-{ref or 'here'}"
    cmd = [sys.executable, "-m", "lepes_cli.main", "sweep", "run", str(_common_spec(tmp))]
    proc = subprocess.Popen(
        [*cmd, "-o", str(out), "--workers", "2"], env=env, cwd=tmp,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    return {"proc": proc, "ref": ref, "out": out, "t0": time.perf_counter(), "load0": os.getloadavg()[0]}


def _common_spec(tmp: Path) -> Path:
    """examples/sweep_optimal.yaml's cases with outputs that both codes name alike (the baseline predates the
    Wh columns and the Pareto front on them); every case computes all its outputs either way."""
    import yaml

    path = tmp / "sweep_optimal_common.yaml"
    if not path.exists():
        spec = yaml.safe_load((ROOT / "examples" / "sweep_optimal.yaml").read_text())
        common = {
            "fixed": spec["fixed"],
            "axes": spec["axes"],
            "outputs": ["peak_abs_tau_*", "rms_tau_*", "solver_status"],
        }
        path.write_text(yaml.safe_dump(common, sort_keys=False))
    return path


def _optimal_finish(run: dict) -> dict:
    """Wait for a run of :func:`_optimal_start`: its CPU time with its workers' (``wait4``: that process alone)."""
    import polars as pl

    _, status, usage = os.wait4(run["proc"].pid, 0)
    run["proc"].returncode = os.waitstatus_to_exitcode(status)
    assert run["proc"].returncode == 0, f"the sweep of {run['ref'] or 'this checkout'} failed"
    wall = time.perf_counter() - run["t0"]
    rows = pl.read_parquet(run["out"] / "results.parquet")
    return {
        "code": run["ref"] or "this checkout",
        "cases": rows.height,
        "failed": int((rows["status"] != "ok").sum()),
        "wall_s": wall,
        "cpu_per_case_s": (usage.ru_utime + usage.ru_stime) / rows.height,
        "cpu_inside_case_s": float(rows["cpu_s"].mean()),
        "load_avg_before_after": [run["load0"], os.getloadavg()[0]],
    }


def _optimal(ref: str, tmp: Path) -> dict:
    """The baseline and this checkout at the same time (each on 2 workers), so that both see the same load."""
    runs = {"baseline": _optimal_start(ref, tmp), "this": _optimal_start(None, tmp)}
    return {name: _optimal_finish(run) for name, run in runs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=128, help="tiny cases per timed sweep (a multiple of 16)")
    parser.add_argument("--samples", type=int, default=200, help="samples per gait cycle of the tiny cases")
    parser.add_argument("--real-cases", type=int, default=8, help="optimal-gait cases per timed sweep (even)")
    parser.add_argument("--only", choices=("tiny", "real", "optimal"), help="run one workload")
    parser.add_argument("--baseline", default=BASELINE, help="commit of the optimal workload's baseline")
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "results_sweep.json")
    args = parser.parse_args()
    doc: dict = {"goals": {"speedup_1_to_2_workers": ">= 1.8", "dask_overhead_vs_pool_pct": "<= 10"}}
    with tempfile.TemporaryDirectory(prefix="lepes-bench-sweep-") as tmp:
        if args.only in (None, "tiny"):
            doc["tiny"] = _workload("tiny", args.cases, 4, args.samples, Path(tmp))
        if args.only in (None, "real"):
            doc["real"] = _workload("real", args.real_cases, 1, args.samples, Path(tmp))
        if args.only in (None, "optimal"):
            doc["optimal"] = _optimal(args.baseline, Path(tmp))
            runs = doc["optimal"]
            doc["goals"]["optimal_cpu_per_case_vs_baseline"] = "<= 0.40"
            doc["optimal_cpu_per_case_vs_baseline"] = (
                runs["this"]["cpu_per_case_s"] / runs["baseline"]["cpu_per_case_s"]
            )
    doc["machine"] = {"cpus": os.cpu_count(), "load_avg_1_5_15": os.getloadavg(), "python": platform.python_version()}
    doc["tiny_samples_per_cycle"] = args.samples
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    for name in ("tiny", "real"):
        if name in doc:
            print(_line(name, doc[name]))
    for which, run in doc.get("optimal", {}).items():
        print(
            f"optimal ({which}, {run['code']}): {run['cases']} cases, {run['failed']} failed, "
            f"{run['wall_s']:.1f} s wall, CPU per case {run['cpu_per_case_s']:.2f} s (all processes), "
            f"{run['cpu_inside_case_s']:.2f} s inside a case"
        )
    if "optimal" in doc:
        print(f"optimal: CPU per case {doc['optimal_cpu_per_case_vs_baseline']:.2f} of the baseline's (goal <= 0.40)")


if __name__ == "__main__":
    main()
