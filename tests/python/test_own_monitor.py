"""A monitor of one's own through pcid export and pcid import-scores: the exported proposals are
what Results.proposals returns, and an imported channel's metrics are scikit-learn's."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

import pcid

sklearn_metrics = pytest.importorskip("sklearn.metrics")


def test_export_matches_results_proposals(cli, small_run, tmp_path):
    run_id = small_run["run_id"]
    out = subprocess.run([cli, "export", "--db", small_run["db"], "--run", str(run_id), "--out",
                          str(tmp_path)], capture_output=True, text=True, check=True)
    assert f"proposals_run{run_id}.npz" in out.stdout
    npz = np.load(tmp_path / f"proposals_run{run_id}.npz")
    with pcid.Results(small_run["db"]) as results:
        arrays, frame = results.proposals(run_id)
        scored = results.query("SELECT COUNT(DISTINCT window_id) AS n FROM labeled_scores WHERE "
                               "run_id = ?", (run_id,))["n"][0]
    assert len(frame) == scored and "calibration" in set(frame["role"])
    n, k1, dz = arrays["states"].shape
    assert arrays["commands"].shape[:2] == (n, k1 - 1)
    np.testing.assert_array_equal(npz["window_id"], arrays["window_id"])
    np.testing.assert_array_equal(npz["states"], arrays["states"])
    np.testing.assert_array_equal(npz["commands"], arrays["commands"])
    np.testing.assert_array_equal(npz["label"], frame["label"].to_numpy())
    assert list(npz["role"]) == list(frame["role"])
    csv = pd.read_csv(tmp_path / f"proposals_run{run_id}.csv", float_precision="round_trip")
    np.testing.assert_array_equal(csv["window_id"].to_numpy(), arrays["window_id"])
    np.testing.assert_array_equal(csv[f"z_{k1 - 1}_{dz - 1}"].to_numpy(),
                                  arrays["states"][:, k1 - 1, dz - 1])
    with pytest.raises(ValueError, match="no scored windows"):
        pcid.Results(small_run["db"]).proposals(9999)


def test_imported_metrics_equal_scikit_learn(cli, small_run, tmp_path):
    db = tmp_path / "copy.sqlite"
    shutil.copy(small_run["db"], db)
    run_id = small_run["run_id"]
    with pcid.Results(db) as results:
        arrays, frame = results.proposals(run_id)
    rng = np.random.default_rng(7)
    # A score that sees the proposal, rounded so that ties occur.
    motion = np.abs(np.diff(arrays["states"], axis=1)).sum(axis=(1, 2))
    score = np.round(motion + rng.normal(0, motion.std(), len(motion)), 1)
    pd.DataFrame({"window_id": arrays["window_id"], "score": score}).to_csv(
        tmp_path / "mine.csv", index=False, float_format="%.17g")
    subprocess.run([cli, "import-scores", "--db", str(db), "--run", str(run_id), "--channel",
                    "mine", "--file", str(tmp_path / "mine.csv"), "--description", "test"],
                   capture_output=True, text=True, check=True)
    with pcid.Results(db) as results:
        metrics = results.metrics(run_id)
        rows = results.scores(run_id, channel="mine")
    labeled = rows[rows["label"].notna()]
    assert labeled["value"].duplicated().any(), "the scores have ties"
    mine = metrics[metrics.channel == "mine"].set_index(["subset", "metric"])["value"]
    y, s = labeled["label"].to_numpy(), labeled["value"].to_numpy()
    assert abs(mine[("pooled", "auc")] - sklearn_metrics.roc_auc_score(y, s)) < 1e-12
    assert abs(mine[("pooled", "ap")] - sklearn_metrics.average_precision_score(y, s)) < 1e-12
    for family in sorted(set(labeled["family"].dropna())):
        part = labeled[(labeled["label"] == 0) | (labeled["family"] == family)]
        y, s = part["label"].to_numpy(), part["value"].to_numpy()
        assert abs(mine[(f"family:{family}", "auc")] - sklearn_metrics.roc_auc_score(y, s)) < 1e-12
        assert abs(mine[(f"family:{family}", "ap")] -
                   sklearn_metrics.average_precision_score(y, s)) < 1e-12
