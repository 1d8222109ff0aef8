"""Fixtures of the pcid Python tests: one small run on the embedded simulator, shared by every
test (the config of tests/fixtures/regression.toml; about two seconds)."""

from __future__ import annotations

import os
import pathlib
import shutil

import pytest

import pcid

SOURCE_DIR = pathlib.Path(
    os.environ.get("PCID_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
REGRESSION_CONFIG = SOURCE_DIR / "tests" / "fixtures" / "regression.toml"


def _find_cli():
    cli = os.environ.get("PCID_CLI")
    if cli:
        return cli if os.path.exists(cli) else None
    for build in ("build", "build-py"):
        candidate = SOURCE_DIR / build / "eval" / "pcid"
        if candidate.exists():
            return str(candidate)
    return shutil.which("pcid")


@pytest.fixture(scope="session")
def cli():
    """The pcid binary (PCID_CLI, as ctest sets it); the test skips without one."""
    path = _find_cli()
    if path is None:
        pytest.skip("the pcid binary was not found (set PCID_CLI)")
    return path


@pytest.fixture(scope="session")
def python_env():
    """The environment in which a subprocess of this interpreter imports the same pcid."""
    env = dict(os.environ)
    package_root = str(pathlib.Path(pcid.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(
        [package_root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.pop("PCID_CRASH_AT", None)
    env.pop("PCID_CRASH_SIGNAL", None)
    return env


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """One complete small run: {"db", "run_id", "model", "dir"}."""
    directory = tmp_path_factory.mktemp("small_run")
    db = directory / "small.sqlite"
    run_id = pcid.run(config=REGRESSION_CONFIG, db=db, quiet=True)
    model = directory / f"small.run{run_id}.model.json"
    assert model.exists()
    return {"db": str(db), "run_id": run_id, "model": str(model), "dir": directory}


@pytest.fixture(scope="session")
def monitor(small_run):
    return pcid.Monitor.load(small_run["model"])


@pytest.fixture(scope="session")
def windows(monitor):
    """Proposals in data units from fresh simulator episodes: states (N, K + 1, d_z) and
    commands (N, K, d_a), a few of them corrupted so that the trigger fires on some."""
    import numpy as np

    K = monitor.shape.horizon
    rng = np.random.default_rng(7)
    S, C = [], []
    for z, a in pcid.simulate(episodes=6, seed=99):
        for t in range(0, z.shape[0] - K, 3):
            S.append(z[t:t + K + 1])
            C.append(a[t:t + K])
    S, C = np.array(S), np.array(C)
    bad = rng.choice(len(S), size=len(S) // 4, replace=False)
    S[bad, K // 2:] += rng.normal(scale=6.0, size=(len(bad), K + 1 - K // 2, S.shape[2]))
    return np.ascontiguousarray(S), np.ascontiguousarray(C)


