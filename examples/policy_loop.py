#!/usr/bin/env python3
"""A policy loop with a pcid monitor in it: score every proposal before it is executed.

A "policy" here replays episodes of the embedded PushT pusher simulator (fresh episodes, not the
ones the model was fitted on): at step t it proposes the next K + 1 states and K commands, the
window of its episode starting at frame t. Every few steps the proposal is corrupted, as a faulty
world model or policy might corrupt it:

    pulse   one proposed state jumps by 25 px (a teleport)
    delay   the states lag the commands by 3 steps
    jitter  4 px Gaussian noise on every proposed state

Each proposal goes through ``Monitor.score`` alone, as it would online, and the loop prints the
trigger and the diagnostic vector g = (rz1, rz2, rz3, ra1, ra2, d_rms, r_spread, u) per step,
then the trigger rate on clean and corrupted steps.

    PYTHONPATH=build/python /usr/bin/python3 examples/policy_loop.py results.run1.model.json \
        --steps 50

With no model file, a tiny run on the simulator (a few seconds) makes one first.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

import pcid

# A small run (the test suite's regression config): fitted in a few seconds.
TINY_RUN = {
    "seed": 3,
    "simulator.episodes": 40,
    "simulator.min_frames": 45,
    "simulator.max_frames": 90,
    "protocol.calibration_windows": 60,
    "protocol.nominal_windows": 70,
    "protocol.windows_per_cell": 8,
    "ensemble.samples": 1024,
    "ensemble.max_iterations": 8,
    "history.samples": 1024,
    "history.max_iterations": 8,
    "direct.samples": 512,
    "direct.max_iterations": 30,
    "channels.spread_calibration_windows": 60,
    "rollout.windows": 40,
    "intervals.replicates": 60,
}


def tiny_model(directory: str) -> str:
    """Runs TINY_RUN into `directory` and returns the path of its model file."""
    db = os.path.join(directory, "policy_loop.sqlite")
    run_id = pcid.run(db=db, overrides=TINY_RUN, quiet=True)
    return os.path.join(directory, f"policy_loop.run{run_id}.model.json")


def corrupt(kind: str, states: np.ndarray, commands: np.ndarray, rng: np.random.Generator):
    """A corrupted copy of the proposal: states (K + 1, d_z), commands (K, d_a)."""
    s, c = states.copy(), commands.copy()
    K = c.shape[0]
    if kind == "pulse":
        j = int(rng.integers(K // 2, K + 1))
        direction = rng.normal(size=s.shape[1])
        s[j] += 25.0 * direction / np.linalg.norm(direction)
    elif kind == "delay":
        lag = 3
        s[lag:] = states[:-lag]
        s[:lag] = states[0]
    elif kind == "jitter":
        s += rng.normal(scale=4.0, size=s.shape)
    return s, c


def proposals(monitor: pcid.Monitor, seed: int):
    """An endless stream of (episode, frame, states, commands) in the data's units."""
    shape = monitor.shape
    if shape.state_dim != shape.command_dim:
        sys.exit("policy_loop: the simulator's commands are position goals (d_a = d_z); "
                 f"this model has d_z = {shape.state_dim}, d_a = {shape.command_dim}")
    K = shape.horizon
    batch = 0
    while True:
        for e, (z, a) in enumerate(pcid.simulate(episodes=20, seed=seed + batch,
                                                 dims=shape.state_dim)):
            for t in range(z.shape[0] - K):
                yield e + 20 * batch, t, z[t:t + K + 1], a[t:t + K]
        batch += 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", nargs="?",
                        help="model file written by pcid run (default: a tiny run)")
    parser.add_argument("--steps", type=int, default=40, help="proposals to score (default 40)")
    parser.add_argument("--every", type=int, default=4,
                        help="corrupt every N-th proposal (default 4; 0 = never)")
    parser.add_argument("--seed", type=int, default=1000,
                        help="simulator seed of the policy's episodes (default 1000)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="pcid-policy-loop-") as tmp:
        model = args.model
        if model is None:
            print("policy_loop: no model given, fitting a tiny one on the simulator ...",
                  file=sys.stderr)
            model = tiny_model(tmp)
        monitor = pcid.Monitor.load(model)

    rng = np.random.default_rng(args.seed)
    kinds = ("pulse", "delay", "jitter")
    g = pcid.DIAGNOSTIC_VECTOR
    print(f"# {monitor!r}, trigger when {monitor.trigger_score} > tau = {monitor.tau:.6g}")
    print(f"{'step':>5} {'ep':>3} {'frame':>5} {'proposal':>8} {'trigger':>7} "
          + " ".join(f"{name:>9}" for name in g))
    counts = {"clean": [0, 0], "corrupted": [0, 0]}  # [steps, triggers]
    elapsed = 0.0
    stream = proposals(monitor, args.seed)
    for step in range(args.steps):
        episode, frame, states, commands = next(stream)
        kind = "clean"
        if args.every > 0 and step % args.every == args.every - 1:
            kind = kinds[(step // args.every) % len(kinds)]
            states, commands = corrupt(kind, states, commands, rng)
        t0 = time.perf_counter()
        r = monitor.score(states, commands)
        elapsed += time.perf_counter() - t0
        bucket = counts["clean" if kind == "clean" else "corrupted"]
        bucket[0] += 1
        bucket[1] += int(r["trigger"])
        print(f"{step:>5} {episode:>3} {frame:>5} {kind:>8} {'STOP' if r['trigger'] else 'ok':>7} "
              + " ".join(f"{r[name]:>9.4g}" for name in g))
    for name, (steps, triggers) in counts.items():
        if steps:
            print(f"# {name}: {triggers}/{steps} triggered")
    if args.steps:
        print(f"# {1e6 * elapsed / args.steps:.1f} us per score() call")
    return 0


if __name__ == "__main__":
    sys.exit(main())
