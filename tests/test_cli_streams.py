"""Issue 11 through real processes and standard streams: a real SIGTERM, two concurrent runs, `-` for
stdin/stdout, standard output redirected into the input."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from lepes_cli.main import app
from test_cli_hostile import listing, one_line, swing_trajectory
from typer.testing import CliRunner

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def lepes(*args: str, **kwargs) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'cli'}"}
    return subprocess.Popen(
        [sys.executable, "-m", "lepes_cli.main", *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, **kwargs,
    )  # fmt: skip


def wait_for(path: Path, proc: subprocess.Popen, seconds: float = 120.0) -> None:
    end = time.monotonic() + seconds
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, f"{path} did not appear"
        time.sleep(0.05)


def test_concurrent_run_fails_at_once_and_sigterm_leaves_the_old_set(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "gait.csv").write_text("old")
    before = listing(tmp_path)
    # The most samples the task generator takes (about 20 s of CPU here): the run must still be going when the
    # SIGTERM comes, after the second run's start-up and refusal. With 20 000 samples (9 s) it once finished first
    # under CI's load.
    first = lepes("gait", "--method", "task", "--samples", "100000", "-o", str(out), cwd=tmp_path)
    wait_for(tmp_path / ".out.lock", first)
    second = lepes("gait", "--samples", "20", "-o", str(out), cwd=tmp_path)
    _, err = second.communicate(timeout=120)
    assert second.returncode == 2
    assert err == f"lepes: error: {out}: cannot write the output: another lepes run (pid {first.pid}) is writing it " \
        "now: wait for it or choose another output\n"  # fmt: skip
    time.sleep(0.5)
    assert first.poll() is None, "the first run ended before the SIGTERM: the test would not test it"
    first.send_signal(signal.SIGTERM)
    _, err = first.communicate(timeout=120)
    assert (first.returncode, err) == (143, "lepes: terminated\n")
    assert listing(tmp_path) == before  # no lock, no staging folder, the old gait.csv as it was


def test_stdout_redirected_into_the_input_is_refused(tmp_path):
    traj = swing_trajectory(tmp_path / "in.csv")
    before = listing(tmp_path)
    with open(traj, "a") as sink:  # `lepes id in.csv -o - >> in.csv`
        env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'cli'}"}
        proc = subprocess.run(
            [sys.executable, "-m", "lepes_cli.main", "id", str(traj), "-o", "-"], stdout=sink, stderr=subprocess.PIPE,
            text=True, env=env, cwd=tmp_path,
        )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr == (
        f"lepes: error: -o -: standard output is the trajectory input {traj} (the same file); redirect it elsewhere\n"
    )
    assert listing(tmp_path) == before


def test_stdin_to_stdout_without_a_sidecar(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = swing_trajectory(tmp_path / "in.csv").read_text()
    res = runner.invoke(app, ["id", "-", "-o", "-"], input=text)
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("t,phase,status,tau_l_hip,") and len(res.stdout.splitlines()) == 41
    assert res.stderr == (  # the CSV owns stdout: no report, the warning on stderr
        "lepes: warning: the CSV goes to standard output: no sidecar written (give --sidecar FILE to keep one)\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


def test_stdin_with_a_sidecar_records_the_bytes_read(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = swing_trajectory(tmp_path / "in.csv").read_text()
    res = runner.invoke(app, ["id", "-", "-o", "-", "--sidecar", "s.json"], input=text)
    assert res.exit_code == 0, res.output
    meta = json.loads((tmp_path / "s.json").read_text())
    assert meta["inputs"]["trajectory"] == {"path": "-", "sha256": hashlib.sha256(text.encode()).hexdigest()}
    assert meta["outputs"]["csv"]["sha256"] == hashlib.sha256(res.stdout.encode()).hexdigest()
    res = runner.invoke(app, ["id", "-", "-o", "r.csv"], input=text)
    assert res.exit_code == 0 and (tmp_path / "r.json").exists()


def test_stdin_that_is_a_terminal_or_empty(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["id", "-", "--phase", "double", "-o", "o.csv"], input="")
    one_line(res, 2, "lepes: error: -: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_gait_refuses_stdout(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["gait", "-o", "-"])
    one_line(res, 2, "lepes: error: -o -: lepes gait writes a folder of files; give a folder")


def test_a_fifo_is_read_with_the_stream_limit(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fifo = tmp_path / "in.csv"
    os.mkfifo(fifo)
    writer = subprocess.Popen(["sh", "-c", f"yes 0.1,double,0,0,0,0,0,0 > '{fifo}'"], stderr=subprocess.DEVNULL)
    try:
        monkeypatch.setenv("LEPES_MAX_STREAM_MB", "1")
        res = runner.invoke(app, ["id", str(fifo), "-o", "o.csv"])
    finally:
        writer.kill()
        writer.wait()
    one_line(res, 2, f"lepes: error: {fifo}: more than 1 MiB from a stream (set LEPES_MAX_STREAM_MB")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]


def test_stdin_redirected_from_the_output_is_refused(tmp_path):
    """`lepes id - -o in.csv < in.csv`: standard input is a regular file, the same as the output."""
    traj = swing_trajectory(tmp_path / "in.csv")
    before = listing(tmp_path)
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'cli'}"}
    with open(traj) as source:
        proc = subprocess.run(
            [sys.executable, "-m", "lepes_cli.main", "id", "-", "-o", str(traj)], stdin=source,
            capture_output=True, text=True, env=env, cwd=tmp_path,
        )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr == (
        f"lepes: error: -o {traj}: the CSV would overwrite the trajectory input - (the same file); "
        "choose another output\n"
    )
    assert listing(tmp_path) == before


def test_sigint_exits_130_and_leaves_nothing(tmp_path):
    before = listing(tmp_path)
    proc = lepes("gait", "--method", "task", "--samples", "100000", "-o", str(tmp_path / "new" / "out"), cwd=tmp_path)
    wait_for(tmp_path / "new" / ".out.lock", proc)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (130, "lepes: interrupted\n")
    assert listing(tmp_path) == before  # the folder it created for the output is gone too


def test_json_and_csv_cannot_share_stdout(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    traj = swing_trajectory(tmp_path / "in.csv")
    res = runner.invoke(app, ["id", str(traj), "-o", "-", "--json"])
    one_line(res, 2, "lepes: error: --json and -o - both write to standard output: keep one")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv"]
