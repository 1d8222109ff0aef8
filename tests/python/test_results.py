"""pcid.Results against direct SQL on the small run's database."""

from __future__ import annotations

import contextlib
import sqlite3

import numpy as np
import pandas as pd
import pytest

import pcid


@pytest.fixture(scope="module")
def results(small_run):
    with pcid.Results(small_run["db"]) as r:
        yield r


def _sql(db, query, *params):
    with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as conn:
        return conn.execute(query, params).fetchall()


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such database"):
        pcid.Results(tmp_path / "none.sqlite")


def test_runs(results, small_run):
    runs = results.runs()
    assert isinstance(runs, pd.DataFrame)
    row = runs.set_index("run_id").loc[small_run["run_id"]]
    assert row["status"] == "complete" and row["seed"] == 3
    assert {"uuid", "config", "data_sha256", "model_path", "heartbeat_at"} <= set(runs.columns)


def test_scores(results, small_run):
    db, run_id = small_run["db"], small_run["run_id"]
    scores = results.scores(run_id)
    assert len(scores) == _sql(db, "SELECT COUNT(*) FROM labeled_scores WHERE run_id = ?",
                               run_id)[0][0]
    labeled = _sql(db, "SELECT COUNT(*) FROM labeled_scores WHERE run_id = ? AND label IS NOT "
                       "NULL", run_id)[0][0]
    assert scores["label"].notna().sum() == labeled
    d_rms = results.scores(run_id, channel="d_rms")
    assert set(d_rms["channel"]) == {"d_rms"}
    # 70 nominal test windows, 6 families x 5 rho x 8 perturbed windows.
    assert (d_rms["label"] == 0).sum() == 70 and (d_rms["label"] == 1).sum() == 240
    assert results.scores(channel="d_rms").shape[0] >= len(d_rms)


def test_metrics_match_sql_and_the_scores(results, small_run):
    db, run_id = small_run["db"], small_run["run_id"]
    metrics = results.metrics(run_id)
    pooled = metrics[(metrics.subset == "pooled") & (metrics.metric == "auc")].set_index(
        "channel")["value"]
    [(auc,)] = _sql(db, "SELECT value FROM metrics WHERE run_id = ? AND channel = 'd_rms' AND "
                        "subset = 'pooled' AND metric = 'auc'", run_id)
    assert pooled["d_rms"] == auc
    # The same AUC from the score rows (Mann-Whitney, ties half).
    rows = results.scores(run_id, "d_rms").dropna(subset=["label"])
    ranks = rows["value"].rank()
    pos = rows["label"] == 1
    n1, n0 = pos.sum(), (~pos).sum()
    mann_whitney = (ranks[pos].sum() - n1 * (n1 + 1) / 2) / (n1 * n0)
    assert mann_whitney == pytest.approx(auc, rel=1e-12)


def test_intervals_channels_params_and_query(results, small_run):
    run_id = small_run["run_id"]
    intervals = results.intervals(run_id)
    assert len(intervals) == _sql(small_run["db"], "SELECT COUNT(*) FROM intervals WHERE "
                                                   "run_id = ?", run_id)[0][0] > 0
    assert set(intervals["method"]) <= {"cluster_bootstrap", "bca", "delong", "wilson"}
    channels = results.channels(run_id)
    assert list(channels["channel"]) == [c["name"] for c in pcid.catalogue()
                                         if c["name"] not in ("d_sim_block", "d_sim_angle")
                                         and not c["closed_loop_only"]]
    assert channels["diagnostic_vector"].sum() == len(pcid.DIAGNOSTIC_VECTOR)
    params = results.params(run_id).set_index("name")
    assert np.isfinite(params.loc["c_sr", "value"])
    q = results.query("SELECT COUNT(*) AS n FROM windows WHERE run_id = ?", (run_id,))
    assert q["n"][0] > 0


def test_read_only(results):
    with pytest.raises(sqlite3.OperationalError, match="readonly"):
        results._conn.execute("DELETE FROM runs")
