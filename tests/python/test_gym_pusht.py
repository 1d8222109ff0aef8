"""Cross-check of pcid's PushT physics against gym-pusht (optional group).

gym-pusht (huggingface/gym-pusht) runs PushT on pymunk. From the same states -- the reference's
reset draws of seeds 0..9 (pcid.reset_state), given to gym-pusht as options["reset_to_state"] and
set in its legacy order (block position before angle), as pcid.PushTEnv does with
legacy_set_state=True -- both run the same 100 uniformly random position goals, and every state is
compared. (gym-pusht's own seeded reset draws from gymnasium's generator, not numpy's legacy
RandomState, so its seeds give other states.) gym-pusht runs in its own interpreter, given by PCID_GYM_PUSHT_PYTHON (default: this
one), so that its numpy need not be pcid's; the test skips with a message where gym_pusht cannot
be imported (``pip install gym-pusht``).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import pcid

HERE = os.path.dirname(os.path.abspath(__file__))
STEPS = 100
SEEDS = list(range(10))


def _gym_pusht_states(states, actions):
    python = os.environ.get("PCID_GYM_PUSHT_PYTHON") or sys.executable
    if not os.path.exists(python):
        pytest.skip(python + " does not exist (scripts/install-deps.sh --gym makes it); skipping")
    request = json.dumps({"states": [s.tolist() for s in states],
                          "actions": [a.tolist() for a in actions]})
    done = subprocess.run([python, os.path.join(HERE, "gym_pusht_reference.py")], input=request,
                          capture_output=True, text=True, timeout=600)
    if done.returncode == 77:
        pytest.skip("gym-pusht is not installed for " + python + " (pip install gym-pusht, or set "
                    "PCID_GYM_PUSHT_PYTHON to an interpreter that has it); skipping")
    assert done.returncode == 0, done.stderr
    return [np.asarray(s) for s in json.loads(done.stdout)["states"]]


def test_same_states_and_commands_give_the_same_physics():
    rng = np.random.default_rng(2024)
    actions = [rng.uniform(0.0, 512.0, size=(STEPS, 2)) for _ in SEEDS]
    starts = [pcid.reset_state(seed) for seed in SEEDS]
    reference = _gym_pusht_states(starts, actions)
    worst = np.zeros(3)
    for start, acts, ref in zip(starts, actions, reference):
        env = pcid.PushTEnv(legacy_set_state=True)
        env.reset(options={"reset_to_state": start})
        mine = [env.state]
        for a in acts:
            env.step(a)
            mine.append(env.state)
        mine = np.asarray(mine)
        assert mine.shape == ref.shape == (STEPS + 1, 5)
        angle = np.abs(np.remainder(mine[:, 4] - ref[:, 4] + np.pi, 2 * np.pi) - np.pi)
        worst = np.maximum(worst, [np.abs(mine[:, :2] - ref[:, :2]).max(),
                                   np.abs(mine[:, 2:4] - ref[:, 2:4]).max(), angle.max()])
    print(f"\ngym-pusht vs pcid over {len(SEEDS)} x {STEPS} steps: pusher {worst[0]:.3g} px, "
          f"block {worst[1]:.3g} px, angle {worst[2]:.3g} rad")
    assert worst[0] < 1e-9
    assert worst[1] < 1e-6 and worst[2] < 1e-8
