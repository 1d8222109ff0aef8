#!/usr/bin/env python3
"""Online scoring speed from Python: Monitor.score per call and Monitor.score_batch throughput.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_scoring.py [MODEL] [--calls 20000]
        [--n 100000] [--threads 1,2] [--no-d-consist]

score: the median (and 10th / 90th percentile) wall time of one call over --calls calls after
a warm-up, on one smooth PushT-like proposal (as bench/online_scoring_bench.cc scores), float64
C-contiguous (read in place).
score_batch: proposals per second for N = --n proposals (windows of simulated episodes, float64
C-contiguous), best of --repeat runs, at each thread count of --threads.

The model set is MODEL (a file written by `pcid run`), else PCID_BENCH_MODEL, else a run with the
full default config on the embedded simulator (about half a minute on two cores), written to
<tmp>/pcid-bench-python/ and reused on the next call, as the C++ benchmark does.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

import pcid


def default_model() -> str:
    directory = os.path.join(tempfile.gettempdir(), "pcid-bench-python")
    os.makedirs(directory, exist_ok=True)
    model = os.path.join(directory, "bench.model.json")
    if not os.path.exists(model):
        print(f"python_scoring: default run on the simulator -> {model}", file=sys.stderr)
        db = os.path.join(directory, "bench.sqlite")
        pcid.run(db=db, overrides={"model_out": model}, quiet=True)
    return model


def smooth_proposal(monitor: pcid.Monitor):
    """The C++ benchmark's proposal: a straight line from the centre, goals with 8 px noise."""
    shape = monitor.shape
    K, d = shape.horizon, shape.state_dim
    rng = np.random.default_rng(1)
    step = np.zeros(d)
    step[0], step[min(1, d - 1)] = 3.0, -2.0
    states = 256.0 + np.arange(K + 1)[:, None] * step[None, :]
    commands = np.zeros((K, shape.command_dim))
    m = min(d, shape.command_dim)
    commands[:, :m] = states[:K, :m] + 8.0 * rng.normal(size=(K, m))
    return np.ascontiguousarray(states), np.ascontiguousarray(commands)


def window_batch(monitor: pcid.Monitor, n: int):
    """N windows of simulated episodes, (N, K + 1, d_z) and (N, K, d_a), C-contiguous."""
    shape = monitor.shape
    K = shape.horizon
    if shape.state_dim != shape.command_dim:
        states, commands = smooth_proposal(monitor)
        return (np.ascontiguousarray(np.broadcast_to(states, (n,) + states.shape)),
                np.ascontiguousarray(np.broadcast_to(commands, (n,) + commands.shape)))
    episodes = pcid.simulate(episodes=50, seed=12345, dims=shape.state_dim)
    rng = np.random.default_rng(2)
    S = np.empty((n, K + 1, shape.state_dim))
    C = np.empty((n, K, shape.command_dim))
    which = rng.integers(len(episodes), size=n)
    for i, e in enumerate(which):
        z, a = episodes[e]
        t = int(rng.integers(z.shape[0] - K))
        S[i] = z[t:t + K + 1]
        C[i] = a[t:t + K]
    return S, C


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", nargs="?", default=os.environ.get("PCID_BENCH_MODEL") or None)
    parser.add_argument("--calls", type=int, default=20000, help="timed score() calls")
    parser.add_argument("--warmup", type=int, default=2000, help="untimed score() calls first")
    parser.add_argument("--n", type=int, default=100000, help="proposals per score_batch call")
    parser.add_argument("--threads", default="1,2", help="thread counts for score_batch")
    parser.add_argument("--repeat", type=int, default=3, help="score_batch runs per thread count")
    parser.add_argument("--no-d-consist", action="store_true",
                        help="load the model without the d_consist channel (Monitor.load's "
                             "d_consist=False)")
    args = parser.parse_args(argv)

    model = args.model or default_model()
    monitor = pcid.Monitor.load(model, d_consist=not args.no_d_consist)
    print(f"model {model}: {monitor!r}")
    print(f"cores: {os.cpu_count()}, load average: "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))

    states, commands = smooth_proposal(monitor)
    score = monitor.score
    for _ in range(args.warmup):
        score(states, commands)
    times = np.empty(args.calls)
    clock = time.perf_counter_ns
    for i in range(args.calls):
        t0 = clock()
        score(states, commands)
        times[i] = clock() - t0
    times /= 1e3
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(args.calls):
        score(states, commands)
    calls = max(args.calls, 1)
    loop_us = 1e6 * (time.perf_counter() - t0) / calls
    cpu_us = 1e6 * (time.process_time() - c0) / calls
    print(f"score: median {np.median(times):.2f} us per call (p10 {np.percentile(times, 10):.2f}, "
          f"p90 {np.percentile(times, 90):.2f}) over {args.calls} calls; a plain loop: "
          f"{loop_us:.2f} us wall, {cpu_us:.2f} us CPU per call")

    S, C = window_batch(monitor, args.n)
    monitor.score_batch(S[: min(1000, args.n)], C[: min(1000, args.n)], threads=1)  # warm-up
    for threads in (int(t) for t in args.threads.split(",")):
        best, best_cpu = float("inf"), float("inf")
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            monitor.score_batch(S, C, threads=threads)
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        print(f"score_batch: N = {args.n}, threads = {threads}: {args.n / best:,.0f} proposals/s "
              f"({1e6 * best / args.n:.2f} us wall, {1e6 * best_cpu / args.n:.2f} us CPU per "
              f"proposal, best of {args.repeat})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
