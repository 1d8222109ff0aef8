"""pcid: runtime monitors at the prediction-control interface, from Python.

A learned policy or world model proposes K + 1 states and K commands; a monitor scores the
proposal against the fitted dynamics before anything is executed (docs/python.md). This package
binds pcid's C++ core (the extension ``pcid._pcid``) with NumPy conventions -- arrays in, arrays
out, ``ValueError`` on bad input -- and reads the results database with pandas.

Online scoring::

    import pcid
    monitor = pcid.Monitor.load("results.run1.model.json")
    monitor.shape            # ProposalShape(state_dim=2, command_dim=2, horizon=32, history=4)
    r = monitor.score(states, commands)        # states (K + 1, d_z), commands (K, d_a), data units
    r["trigger"], r["d_rms"]                   # bool, float: every channel, catalogue order
    g = [r[c] for c in pcid.DIAGNOSTIC_VECTOR] # (rz1, rz2, rz3, ra1, ra2, d_rms, r_spread, u)
    batch = monitor.score_batch(S, C, threads=0)   # S (N, K + 1, d_z), C (N, K, d_a)
    batch["d_max"]                             # (N,) float64; batch["trigger"] (N,) bool

Runs and their results::

    run_id = pcid.run(db="results.sqlite", overrides={"protocol.windows_per_cell": 20})
    res = pcid.Results("results.sqlite")
    res.metrics(run_id)                        # pandas DataFrame of the `metrics` table

Contents
--------
Monitor            a loaded model set: ``load``, ``shape``, ``channels``, ``keys``, ``score``,
                   ``score_batch`` (the C++ ``pcid::eval::Monitor``)
run                the evaluation protocol, as ``pcid run`` (returns the run id)
config_text        the effective configuration ``run`` would use, as TOML
default_config     the built-in default configuration (configs/pusht.toml), as TOML
simulate           episodes of the embedded PushT pusher simulator, as arrays
load_data          the episodes a run would read (any data format, or the simulator), as arrays
lerobot            LeRobot datasets with pyarrow: ``load_episodes``, ``convert`` (zarr, CSV, HDF5
                   to LeRobot v3.0 or v2.1); ``have_lerobot_reader()`` says whether the C++
                   reader behind ``run(data=DIR)`` is built
catalogue          the channel catalogue (definitions, equations, what each channel supports)
Results            the results database as pandas DataFrames
PushTEnv           PushT's rigid-body physics (Chipmunk2D) with gymnasium's reset/step API
FlowPolicy         a run's fitted flow-matching chunk policy (closed_loop.policy =
                   "flow_matching"), loaded from <db>.run<ID>.flow_policy.json: ``sample``
GYM_ENV_ID         "pcid/PushT-v0": ``gymnasium.make(pcid.GYM_ENV_ID)`` where gymnasium is
                   installed (pcid.gym_env.PushTGymEnv, gym-pusht's spaces and render mode)
reset_state        the state the reference PushT's reset draws for a seed
DIAGNOSTIC_VECTOR  the channel names of the diagnostic vector g, in the paper's order
ProposalShape      the namedtuple of ``Monitor.shape``
code_version       the pcid code version of this build
"""

from __future__ import annotations

import errno
import os
import sqlite3
import urllib.parse
from typing import Any, Optional

from ._pcid import (
    DIAGNOSTIC_VECTOR,
    FlowPolicy,
    Monitor,
    ProposalShape,
    catalogue,
    code_version,
    config_text,
    default_config,
    have_lerobot_reader,
    load_data,
    read_proposals,
    simulate,
)
from ._pcid import run as _run
from .physics import PushTEnv, reset_state

__version__ = code_version.split("+", 1)[0]

GYM_ENV_ID = "pcid/PushT-v0"


def run(config=None, data=None, db=None, seed=None, protocol=None, overrides=None, quiet=False,
        channels=None, channel_batch_size=4096, policy=None, episodes=None,
        data_source=None) -> int:
    if data is not None and episodes is None and not have_lerobot_reader():
        from . import lerobot

        if lerobot.is_dataset(data):  # read with pyarrow, run on the episodes in memory
            episodes = lerobot.episodes_for_run(data, config, overrides)
            data_source = f"{os.fspath(data)} (read with pyarrow)"
            data = None
    return _run(config, data, db, seed, protocol, overrides, quiet, channels, channel_batch_size,
                policy, episodes, data_source)


run.__doc__ = _run.__doc__ + """

Where pcid was built without the C++ LeRobot reader (``have_lerobot_reader()`` is False), a
LeRobot dataset given as ``data`` is read with pyarrow (``pcid.lerobot.episodes_for_run``) and run
from the episodes in memory; the rows are the same as the C++ reader's."""


def _register_gymnasium() -> None:
    """Registers pcid/PushT-v0 (pcid.gym_env.PushTGymEnv) with gymnasium, where it is installed."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        return
    import gymnasium

    if GYM_ENV_ID not in gymnasium.registry:
        gymnasium.register(id=GYM_ENV_ID, entry_point="pcid.gym_env:PushTGymEnv",
                           max_episode_steps=300)


_register_gymnasium()

__all__ = [
    "DIAGNOSTIC_VECTOR",
    "FlowPolicy",
    "GYM_ENV_ID",
    "Monitor",
    "ProposalShape",
    "PushTEnv",
    "Results",
    "catalogue",
    "code_version",
    "config_text",
    "default_config",
    "run",
    "reset_state",
    "simulate",
]


class Results:
    """A pcid results database (SQLite), read-only, as pandas DataFrames.

    ``Results(db_path)`` opens the file read-only (an SQLite ``file:...?mode=ro`` URI: nothing is
    ever written, and runs still being written by another process are seen as they commit).
    Every method returns a ``pandas.DataFrame`` with the columns of the table or view it reads;
    the columns are documented in docs/database.md. ``run_id=None``
    means every run.

    Use it as a context manager, or call ``close()``, to close the connection.

    Raises
    ------
    FileNotFoundError
        ``db_path`` does not exist.
    """

    def __init__(self, db_path: str | os.PathLike[str]):
        path = os.fspath(db_path)
        if not os.path.isfile(path):
            raise FileNotFoundError(errno.ENOENT, f"{path}: no such database", path)
        self.path = path
        uri = "file:" + urllib.parse.quote(os.path.abspath(path)) + "?mode=ro"
        self._conn = sqlite3.connect(uri, uri=True, check_same_thread=False)

    # -- plumbing -------------------------------------------------------------------------------

    def close(self) -> None:
        """Closes the connection; later calls raise ``sqlite3.ProgrammingError``."""
        self._conn.close()

    def __enter__(self) -> "Results":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"pcid.Results({self.path!r})"

    def query(self, sql: str, params: tuple | dict = ()) -> "pandas.DataFrame":  # noqa: F821
        """Any read-only SQL, e.g. the example queries of docs/database.md, as a DataFrame.

        ``params`` fills ``?`` (a tuple) or ``:name`` (a dict) placeholders.
        """
        import pandas

        return pandas.read_sql_query(sql, self._conn, params=params)

    def _select(self, table: str, order: str, **where: Any) -> "pandas.DataFrame":  # noqa: F821
        clauses = [f"{column} = ?" for column, value in where.items() if value is not None]
        values = tuple(value for value in where.values() if value is not None)
        sql = f"SELECT * FROM {table}"
        if clauses:
            sql += " WHERE " + " AND ".join(clauses)
        return self.query(sql + f" ORDER BY {order}", values)

    # -- tables ---------------------------------------------------------------------------------

    def runs(self) -> "pandas.DataFrame":  # noqa: F821
        """The ``runs`` table, one row per run: run_id, uuid, label, status ('running' /
        'complete' / 'failed'), protocol, seed, config (TOML), data_source, data_sha256,
        code_version, started_at, finished_at, error, model_path, host, pid, heartbeat_at."""
        return self._select("runs", "run_id")

    def scores(
        self, run_id: Optional[int] = None, channel: Optional[str] = None
    ) -> "pandas.DataFrame":  # noqa: F821
        """The ``labeled_scores`` view: every score row joined with its window.

        Columns: run_id, window_id, role, episode, start, family, rho, base_window_id, source,
        channel, value, label (1 perturbed, 0 nominal test, NaN for the other roles). One row per
        window per channel; ``channel`` (e.g. "d_rms") keeps one channel.
        """
        return self._select("labeled_scores", "run_id, window_id, channel",
                            run_id=run_id, channel=channel)

    def metrics(self, run_id: Optional[int] = None) -> "pandas.DataFrame":  # noqa: F821
        """The ``metrics`` table: run_id, channel, subset ('pooled', 'family:<name>',
        'cell:<family>:<rho>', 'nominal'), metric ('auc', 'ap', 'n_pos', 'n_neg', 'prevalence',
        'rate'), value."""
        return self._select("metrics", "run_id, channel, subset, metric", run_id=run_id)

    def intervals(self, run_id: Optional[int] = None) -> "pandas.DataFrame":  # noqa: F821
        """The ``intervals`` table: run_id, channel (or 'a-b' for a paired difference), subset,
        metric, method ('cluster_bootstrap', 'bca', 'delong', 'wilson'), level, estimate, lower,
        upper (NaN where undefined), replicates, seed."""
        return self._select("intervals", "run_id, channel, subset, metric, method",
                            run_id=run_id)

    def channels(self, run_id: Optional[int] = None) -> "pandas.DataFrame":  # noqa: F821
        """The run's channel catalogue (table ``channels``): run_id, channel, position, kind
        ('score' / 'component' / 'decision'), label, definition, equation, table1_row, supports,
        does_not_establish, diagnostic_vector, is_binary, paper_auc, paper_ap, and for a channel
        brought in by ``pcid import-scores`` direction, source_file, source_sha256, imported_at."""
        return self._select("channels", "run_id, position", run_id=run_id)

    def closed_loop_episodes(self, run_id: Optional[int] = None) -> "pandas.DataFrame":  # noqa: F821
        """The ``closed_loop_episodes`` table (docs/closed_loop.md): run_id, episode, purpose
        ('calibration' / 'test'), shift, level, onset_step (NaN without a fault), seed, policy,
        success (0 / 1), steps, final_coverage, max_coverage (the episode's highest), scale_x,
        scale_y (the T's scales where the shift sets them, NaN otherwise). Empty for a run
        without a closed loop."""
        return self._select("closed_loop_episodes", "run_id, episode", run_id=run_id)

    def closed_loop_scores(
        self, run_id: Optional[int] = None, channel: Optional[str] = None
    ) -> "pandas.DataFrame":  # noqa: F821
        """The ``closed_loop_scores`` view: every closed-loop score row with its proposal and
        episode. Columns: run_id, window_id, episode, step, purpose, shift, level, onset_step,
        success, deviation (px), realised, label (1: not realised), channel, value."""
        return self._select("closed_loop_scores", "run_id, window_id, channel", run_id=run_id,
                            channel=channel)

    def params(self, run_id: Optional[int] = None) -> "pandas.DataFrame":  # noqa: F821
        """The ``run_params`` table: run_id, name, value, text (standardization, reference
        scales, plant gains, c_sr, tau, ...)."""
        return self._select("run_params", "run_id, name", run_id=run_id)

    def proposals(self, run_id: int) -> tuple[dict[str, "numpy.ndarray"], "pandas.DataFrame"]:  # noqa: F821
        """Every scored window of a run, calibration windows included, as ``pcid export`` writes
        it (docs/own_monitor.md): what a monitor of your own scores.

        Returns ``(arrays, frame)``. ``arrays`` holds "window_id" (N,) int64, "states"
        (N, K + 1, d_z) and "commands" (N, K, d_a) float64 in data units (the stored
        standardized proposal mapped back with the run's train-split statistics,
        x = x~ (std + epsilon) + mean, by pcid's C++ reader: the arrays ``pcid export`` writes,
        bit for bit). ``frame`` has one row per window, in the same order: window_id, role,
        family ("" when not perturbed), rho (NaN when not perturbed), episode, start,
        base_window_id (0 for none), label (1 perturbed, 0 nominal, -1 otherwise), source ("" but
        for a predictor's forecast or a closed-loop proposal), and for a closed-loop proposal
        (role 'closed_loop', start its control step) realised and its episode's success (1 / 0;
        -1 otherwise).

        Raises
        ------
        ValueError
            The run does not exist or has no scored windows, or the file has an older schema
            (opened read-only, it cannot be upgraded: open it once with pcid, e.g.
            ``pcid runs --db FILE``).
        """
        import pandas

        arrays, columns = read_proposals(self.path, int(run_id))
        return arrays, pandas.DataFrame(columns)
