"""Runs gym-pusht (huggingface/gym-pusht, the Python package ``gym_pusht``) for the cross-check in
test_gym_pusht.py: reads {"states": [[5 numbers], ...], "actions": [[[x, y], ...], ...]} as JSON on
stdin (each episode reset to its state with options={"reset_to_state": ...}),
writes {"states": [[[agent x, y, block x, y, angle], ...], ...]} (the reset state, then one per
step; the angle unwrapped, from info["block_pose"]) as JSON on stdout. Exits 77 when gym_pusht
cannot be imported. Run by its own interpreter, so that gym-pusht's numpy need not be pcid's.
"""

import json
import sys

try:
    import gymnasium as gym
    import gym_pusht  # noqa: F401  (registers gym_pusht/PushT-v0)
    import numpy as np
except ImportError as e:  # pragma: no cover - depends on the machine
    print(f"gym_pusht not importable: {e}", file=sys.stderr)
    sys.exit(77)

request = json.load(sys.stdin)
out = []
for state, actions in zip(request["states"], request["actions"]):
    env = gym.make("gym_pusht/PushT-v0", obs_type="state").unwrapped
    _, info = env.reset(options={"reset_to_state": np.asarray(state, dtype=np.float64)})
    rows = [list(info["pos_agent"]) + list(info["block_pose"])]
    for a in actions:
        _, _, _, _, info = env.step(np.asarray(a, dtype=np.float64))
        rows.append(list(info["pos_agent"]) + list(info["block_pose"]))
    out.append([[float(v) for v in r] for r in rows])
json.dump({"states": out}, sys.stdout)
