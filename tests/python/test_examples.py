"""examples/policy_loop.py and bench/python_scoring.py run (a few steps, tiny counts)."""

from __future__ import annotations

import subprocess
import sys

from conftest import SOURCE_DIR


def _run(args, env):
    proc = subprocess.run([sys.executable] + args, env=env, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.splitlines()


def test_policy_loop_with_a_model(small_run, python_env):
    lines = _run([str(SOURCE_DIR / "examples" / "policy_loop.py"), small_run["model"],
                  "--steps", "8", "--every", "4"], python_env)
    header = lines[1].split()
    assert header[:5] == ["step", "ep", "frame", "proposal", "trigger"]
    assert header[5:] == ["rz1", "rz2", "rz3", "ra1", "ra2", "d_rms", "r_spread", "u"]
    steps = [l.split() for l in lines[2:10]]
    assert [int(s[0]) for s in steps] == list(range(8))
    assert steps[3][3] == "pulse" and steps[3][4] == "STOP"
    assert all(len(s) == 13 for s in steps)
    assert lines[-1].endswith("us per score() call")


def test_policy_loop_fits_a_tiny_model_when_given_none(python_env):
    lines = _run([str(SOURCE_DIR / "examples" / "policy_loop.py"), "--steps", "3"], python_env)
    assert len([l for l in lines if not l.startswith("#")]) == 4  # header and three steps


def test_bench_runs(small_run, python_env):
    lines = _run([str(SOURCE_DIR / "bench" / "python_scoring.py"), small_run["model"],
                  "--calls", "200", "--warmup", "10", "--n", "300", "--threads", "1,2",
                  "--repeat", "1"], python_env)
    assert any(l.startswith("score: median") for l in lines)
    assert sum(l.startswith("score_batch: N = 300") for l in lines) == 2


def test_own_monitor(cli, small_run, python_env, tmp_path):
    import shutil

    db = tmp_path / "own.sqlite"
    shutil.copy(small_run["db"], db)
    lines = _run([str(SOURCE_DIR / "examples" / "own_monitor.py"), str(db), "--pcid", cli],
                 python_env)
    assert lines[0].startswith(f"run {small_run['run_id']}: pooled ROC AUC")
    names = [l.split()[0] for l in lines[1:4]]
    assert names == ["d_rms", "knn", "iforest"]
    assert lines[4].lstrip().startswith("d_rms - knn")
    assert any(l.startswith("SELECT channel, estimate") for l in lines)
