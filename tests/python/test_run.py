"""pcid.run and pcid.config_text: the CLI's options, overrides checked as in a config file,
errors, and Ctrl-C (fault injection in a subprocess)."""

from __future__ import annotations

import contextlib
import signal
import sqlite3
import subprocess
import sys
import textwrap
import tomllib

import pytest

import pcid
from conftest import REGRESSION_CONFIG


def _sql(db, query, *params):
    with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as conn:
        return conn.execute(query, params).fetchall()


def test_small_run_is_complete_and_handlers_are_restored(small_run):
    assert _sql(small_run["db"], "SELECT status FROM runs WHERE run_id = ?",
                small_run["run_id"]) == [("complete",)]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_run_with_overrides_and_named_options(tmp_path):
    db = tmp_path / "overrides.sqlite"
    run_id = pcid.run(config=str(REGRESSION_CONFIG), db=db, seed=5, quiet=True,
                      overrides={"protocol.windows_per_cell": 4, "seed": 1,
                                 "rollout": {"windows": 10}, "intervals.replicates": 20,
                                 "label": "from python"})
    assert isinstance(run_id, int)
    [(status, seed, label, config)] = _sql(
        db, "SELECT status, seed, label, config FROM runs WHERE run_id = ?", run_id)
    assert (status, seed, label) == ("complete", 5, "from python")  # the named seed wins
    assert "windows_per_cell = 4" in config
    # 6 families x 5 rho values x 4 windows per cell.
    assert _sql(db, "SELECT COUNT(*) FROM windows WHERE run_id = ? AND role = 'perturbed'",
                run_id) == [(120,)]
    assert (tmp_path / f"overrides.run{run_id}.model.json").exists()


def test_config_text_applies_options_like_the_cli():
    text = pcid.config_text(seed=9, protocol="rerun", db="x.sqlite", data="d.csv",
                            overrides={"protocol.rho": [1.0, 2.0], "ensemble.members": 3,
                                       "split": {"order": "index"}})
    c = tomllib.loads(text)
    assert (c["seed"], c["db"], c["data"]["path"]) == (9, "x.sqlite", "d.csv")
    assert (c["protocol"]["name"], c["protocol"]["rho"]) == ("rerun", [1.0, 2.0])
    assert (c["ensemble"]["members"], c["split"]["order"]) == (3, "index")
    assert pcid.config_text(overrides={"seed": 0}) == pcid.config_text()
    small = tomllib.loads(pcid.config_text(config=REGRESSION_CONFIG))
    assert (small["seed"], small["protocol"]["windows_per_cell"]) == (3, 8)
    assert "windows_per_cell" in pcid.default_config()


@pytest.mark.parametrize("overrides, message", [
    ({"protocol.windows_per_cel": 20}, r"config error: .*protocol\.windows_per_cel: unknown key"),
    ({"no_such_section.key": 1}, r"no_such_section\.key: unknown key"),
    ({"seed": -1}, r"seed: must be >= 0"),
    ({"protocol.windows_per_cell": "many"}, r"protocol\.windows_per_cell: expected an integer"),
    ({"protocol.name": "sometimes"}, r"protocol"),
    ({"seed.x": 1}, r"seed\.x: 'seed' is not a section"),
    ({"seed": None}, r"seed: None is not a config value"),
    ({"seed": object()}, r"seed: a value of type object is not a config value"),
    ({"seed": 2 ** 64}, r"seed: 18446744073709551616 does not fit a 64-bit integer"),
    ({"protocol.rho": [[1.0]]}, r"protocol\.rho \(element\): a value of type list"),
    ({3: 1}, r"overrides: keys must be str"),
])
def test_bad_overrides_raise_value_error_naming_the_key(tmp_path, overrides, message):
    db = tmp_path / "bad.sqlite"
    with pytest.raises(ValueError, match=message):
        pcid.run(db=db, overrides=overrides, quiet=True)
    assert not db.exists()  # nothing was started


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="overrides must be a dict"):
        pcid.run(overrides=[("seed", 1)])
    with pytest.raises(ValueError, match=r"protocol\.name"):
        pcid.run(db=tmp_path / "p.sqlite", protocol="sometimes", quiet=True)
    with pytest.raises(FileNotFoundError, match="nope.toml: cannot open config file"):
        pcid.run(config=tmp_path / "nope.toml")
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[protocol]\nwindows_per_cell = 'x'\n")
    with pytest.raises(ValueError, match=r"bad\.toml: protocol\.windows_per_cell"):
        pcid.run(config=bad_toml)


def test_a_data_error_fails_the_run(tmp_path):
    db = tmp_path / "data.sqlite"
    with pytest.raises(ValueError, match=r"data error: .*missing\.zarr"):
        pcid.run(db=db, data=tmp_path / "missing.zarr", quiet=True)
    [(status, error)] = _sql(db, "SELECT status, error FROM runs")
    assert status == "failed" and "missing.zarr" in error
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


@pytest.mark.parametrize("signal_name", ["INT", "TERM"])
def test_ctrl_c_raises_keyboard_interrupt_and_fails_the_run(tmp_path, python_env, signal_name):
    db = tmp_path / "interrupted.sqlite"
    script = textwrap.dedent(f"""
        import signal, sys
        import pcid
        before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
        try:
            pcid.run(config={str(REGRESSION_CONFIG)!r}, db={str(db)!r}, quiet=True)
        except KeyboardInterrupt as e:
            assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
            print("KeyboardInterrupt:", e)
            sys.exit(0)
        sys.exit(3)
    """)
    env = dict(python_env, PCID_CRASH_AT="fit:1", PCID_CRASH_SIGNAL=signal_name)
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "KeyboardInterrupt: interrupted by signal; the run is marked failed" in proc.stdout
    assert _sql(db, "SELECT status, error FROM runs") == [("failed", "interrupted by signal")]


def test_simulate():
    import numpy as np

    episodes = pcid.simulate(episodes=3, seed=4, min_frames=40, max_frames=50)
    assert len(episodes) == 3
    for states, commands in episodes:
        assert states.dtype == np.float64 and states.flags.c_contiguous
        assert states.shape == commands.shape and states.shape[1] == 2
        assert 40 <= states.shape[0] <= 50
        assert np.all((states > -100) & (states < 612))
    again = pcid.simulate(episodes=3, seed=4, min_frames=40, max_frames=50)
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(episodes, again))
    assert pcid.simulate(episodes=1, dims=3)[0][0].shape[1] == 3
    with pytest.raises(ValueError, match="simulator"):
        pcid.simulate(episodes=0)
    with pytest.raises(ValueError, match="seed must be >= 0"):
        pcid.simulate(seed=-1)
