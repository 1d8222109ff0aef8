#!/usr/bin/python3
"""Window-level drift of the scores between two runs of the same config and seed on inputs that
differ by a tiny perturbation (bench/sensitivity.sh): for each channel, the relative change
|a - b| / max(|a|, floor) over the windows both runs hold (same role, episode, start, family,
rho), at the 50th, 99th percentile and the maximum.

Usage: bench/score_drift.py A.sqlite B.sqlite [--run-a 1] [--run-b 1] [--channels d_rms,u,r_spread]
"""
import argparse
import sqlite3

import numpy as np

QUERY = """
SELECT w.role, w.episode, w.start, IFNULL(w.family, ''), IFNULL(w.rho, 0), s.channel, s.value
FROM scores s JOIN windows w USING (window_id)
WHERE w.run_id = ? AND w.role IN ('calibration', 'nominal', 'perturbed', 'spread_calibration')
"""


def rows(path: str, run: int) -> dict:
    with sqlite3.connect(path) as db:
        return {r[:6]: r[6] for r in db.execute(QUERY, (run,))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--run-a", type=int, default=1)
    p.add_argument("--run-b", type=int, default=1)
    p.add_argument("--channels", default="d_rms,u,r_spread,d_max,r_state")
    p.add_argument("--floor", type=float, default=1e-12, help="denominator floor")
    a = p.parse_args()
    ra, rb = rows(a.a, a.run_a), rows(a.b, a.run_b)
    common = ra.keys() & rb.keys()
    if not common:
        raise SystemExit("the two runs share no windows (different data lengths or seeds?)")
    print(f"{len(common) // max(1, len({k[5] for k in common}))} windows in common")
    print(f"{'channel':10s} {'p50':>10s} {'p99':>10s} {'max':>10s}")
    for ch in a.channels.split(","):
        keys = [k for k in common if k[5] == ch]
        x = np.array([ra[k] for k in keys])
        y = np.array([rb[k] for k in keys])
        rel = np.abs(x - y) / np.maximum(np.abs(x), a.floor)
        q50, q99 = np.percentile(rel, [50, 99])
        print(f"{ch:10s} {q50:10.2e} {q99:10.2e} {rel.max():10.2e}")


if __name__ == "__main__":
    main()
