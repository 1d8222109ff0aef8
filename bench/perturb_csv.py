#!/usr/bin/python3
"""Writes a copy of a LeRobot-style CSV with every state and command value multiplied by
(1 + eps * g), g ~ N(0, 1) drawn per value from a seeded generator: the input perturbation of
bench/sensitivity.sh.

Usage: bench/perturb_csv.py IN.csv OUT.csv [--eps 1e-7] [--seed 0]
"""
import argparse

import numpy as np
import pandas as pd


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--eps", type=float, default=1e-7, help="relative size (default 1e-7)")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    df = pd.read_csv(a.input)
    cols = [c for c in df.columns if c.startswith("observation.state.") or c.startswith("action.")]
    if not cols:
        raise SystemExit(f"{a.input}: no observation.state.* or action.* columns")
    rng = np.random.default_rng(a.seed)
    values = df[cols].to_numpy(dtype=np.float64)
    df[cols] = values * (1.0 + a.eps * rng.standard_normal(values.shape))
    df.to_csv(a.output, index=False, float_format="%.17g")


if __name__ == "__main__":
    main()
