"""scikit-learn's proposal-level AUC and AP of a run's closed-loop rows, against pcid's metrics.

Usage: sklearn_closed_loop.py DB RUN

Reads the closed_loop_scores view (test episodes; label 1 = not realised) and, per channel and
proposal subset (closed_loop and closed_loop:<shift>:<level>), compares
sklearn.metrics.roc_auc_score and average_precision_score with the metrics table's auc and ap.
Prints one line per comparison ("subset channel metric pcid sklearn") and exits 1 when any differs
by more than 1e-12 or none was made; 3 when numpy or scikit-learn cannot be imported.
"""

import sqlite3
import sys

try:
    import numpy as np
    from sklearn.metrics import average_precision_score, roc_auc_score
except ImportError as e:
    print(f"scikit-learn unavailable: {e}", file=sys.stderr)
    sys.exit(3)


def level_text(level):
    text = repr(float(level))
    return text[:-2] if text.endswith(".0") else text


def main(db, run):
    con = sqlite3.connect(db)
    rows = con.execute(
        "SELECT channel, shift, level, label, value FROM closed_loop_scores "
        "WHERE run_id = ? AND purpose = 'test' ORDER BY window_id", (run,)).fetchall()
    metrics = {(s, c, m): v for c, s, m, v in con.execute(
        "SELECT channel, subset, metric, value FROM metrics WHERE run_id = ? AND "
        "subset LIKE 'closed_loop%' AND metric IN ('auc', 'ap')", (run,))}
    groups = {}
    for channel, shift, level, label, value in rows:
        for subset in ("closed_loop", f"closed_loop:{shift}:{level_text(level)}"):
            groups.setdefault((subset, channel), ([], []))
            groups[(subset, channel)][0].append(label)
            groups[(subset, channel)][1].append(value)
    compared, bad = 0, 0
    for (subset, channel), (y, s) in sorted(groups.items()):
        y, s = np.array(y), np.array(s)
        if y.min() == y.max():
            continue
        for metric, fn in (("auc", roc_auc_score), ("ap", average_precision_score)):
            ours = metrics.get((subset, channel, metric))
            theirs = float(fn(y, s))
            print(subset, channel, metric, ours, theirs)
            compared += 1
            if ours is None or abs(ours - theirs) > 1e-12:
                bad += 1
    print(f"{compared} compared, {bad} differ")
    return 0 if compared > 0 and bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2])))
