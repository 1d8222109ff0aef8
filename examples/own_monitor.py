#!/usr/bin/env python3
"""Two monitors of one's own, evaluated exactly as pcid's channels are.

Takes a results database with a complete run, builds two monitors with scikit-learn, imports
their scores with ``pcid import-scores`` and prints their AUC with 95 % cluster-bootstrap
intervals and their paired difference against d_rms, then the SQL that reads the same numbers.

- knn: the distance of a window's transitions (z_t, a_t, z_{t+1} - z_t) to their k nearest
  neighbours among the calibration windows' transitions, the largest over the window;
- iforest: an IsolationForest on per-window features (the mean and largest absolute step of each
  state and command coordinate), its anomaly score -score_samples.

Both are fitted on the calibration windows -- nominal data held out from the test episodes, the
data a deployed monitor may see -- and score every window, calibration included, as import
requires. The database is written to (two channels are added): pass a copy to keep the original.

Usage: own_monitor.py DB [--run ID] [--pcid PATH] [--neighbours K]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

import pcid


def transitions(states: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """(N, K + 1, d_z), (N, K, d_a) -> (N, K, 2 d_z + d_a) rows (z_t, a_t, z_{t+1} - z_t)."""
    return np.concatenate([states[:, :-1], commands, np.diff(states, axis=1)], axis=2)


def window_features(states: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """(N, K + 1, d_z), (N, K, d_a) -> (N, 2 (d_z + d_a)): mean and largest absolute step."""
    parts = []
    for x in (states, commands):
        step = np.abs(np.diff(x, axis=1))
        parts += [step.mean(axis=1), step.max(axis=1)]
    return np.concatenate(parts, axis=1)


def knn_scores(states, commands, fit, neighbours):
    from sklearn.neighbors import NearestNeighbors

    t = transitions(states, commands)
    scale = t[fit].reshape(-1, t.shape[2]).std(axis=0) + 1e-9
    reference = (t[fit] / scale).reshape(-1, t.shape[2])
    nn = NearestNeighbors(n_neighbors=neighbours).fit(reference)
    distance, _ = nn.kneighbors((t / scale).reshape(-1, t.shape[2]))
    return distance.mean(axis=1).reshape(t.shape[0], t.shape[1]).max(axis=1)


def iforest_scores(states, commands, fit, seed=0):
    from sklearn.ensemble import IsolationForest

    f = window_features(states, commands)
    forest = IsolationForest(n_estimators=200, random_state=seed).fit(f[fit])
    return -forest.score_samples(f)


def import_scores(binary, db, run_id, name, ids, scores, description, workdir):
    path = Path(workdir) / f"{name}.csv"
    pd.DataFrame({"window_id": ids, "score": scores}).to_csv(path, index=False,
                                                             float_format="%.17g")
    subprocess.run([binary, "import-scores", "--db", str(db), "--run", str(run_id), "--channel",
                    name, "--file", str(path), "--description", description], check=True,
                   stdout=subprocess.DEVNULL)


SQL_AUC = """SELECT channel, estimate, lower, upper FROM intervals
WHERE run_id = ? AND subset = 'pooled' AND metric = 'auc' AND method = 'cluster_bootstrap'
  AND channel IN ('knn', 'iforest', 'd_rms', 'd_rms-knn', 'd_rms-iforest')"""


def report(db, run_id):
    with pcid.Results(db) as results:
        rows = results.query(SQL_AUC, (run_id,)).set_index("channel")
    print(f"run {run_id}: pooled ROC AUC, 95 % cluster-bootstrap interval over test episodes")
    for channel in ("d_rms", "knn", "iforest"):
        r = rows.loc[channel]
        print(f"  {channel:8s} {r.estimate:.3f} [{r.lower:.3f}, {r.upper:.3f}]")
    for channel in ("knn", "iforest"):
        r = rows.loc[f"d_rms-{channel}"]
        print(f"  d_rms - {channel:8s} {r.estimate:+.3f} [{r.lower:+.3f}, {r.upper:+.3f}]"
              "  (paired: the same windows and bootstrap replicates)")
    print("\nThe same numbers in SQL:\n" + SQL_AUC.replace("?", str(run_id)) + ";")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("db", help="results database with a complete run (written to)")
    parser.add_argument("--run", type=int, default=0, help="run id (default: the latest)")
    parser.add_argument("--pcid", default=shutil.which("pcid") or "pcid", help="pcid binary")
    parser.add_argument("--neighbours", type=int, default=5)
    args = parser.parse_args(argv)
    with pcid.Results(args.db) as results:
        run_id = args.run or int(results.runs().query("status == 'complete'")["run_id"].max())
        arrays, frame = results.proposals(run_id)
    fit = (frame["role"] == "calibration").to_numpy()
    states, commands, ids = arrays["states"], arrays["commands"], arrays["window_id"]
    with tempfile.TemporaryDirectory() as workdir:
        import_scores(args.pcid, args.db, run_id, "knn",
                      ids, knn_scores(states, commands, fit, args.neighbours),
                      f"{args.neighbours}-NN distance of transitions to calibration transitions",
                      workdir)
        import_scores(args.pcid, args.db, run_id, "iforest", ids,
                      iforest_scores(states, commands, fit),
                      "IsolationForest on per-window step features", workdir)
    report(args.db, run_id)
    return 0


if __name__ == "__main__":
    sys.exit(main())
