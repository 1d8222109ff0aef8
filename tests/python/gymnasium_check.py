"""Run by test_gymnasium.py in an interpreter that has gymnasium (PCID_GYM_PUSHT_PYTHON): steps
pcid/PushT-v0 through gymnasium.make and pcid.PushTEnv side by side and prints a JSON summary.
Exit 77 when gymnasium cannot be imported."""

import json
import sys

try:
    import gymnasium
    from gymnasium.utils.env_checker import check_env
except ImportError:
    sys.exit(77)

import numpy as np

import pcid

STEPS = 1000
env = gymnasium.make(pcid.GYM_ENV_ID, render_mode="rgb_array")
check_env(env.unwrapped, skip_render_check=False)
twin = pcid.PushTEnv()
actions = np.random.default_rng(7).uniform(0, 512, size=(STEPS, 2)).astype(np.float32)
seed, differing, resets, truncations = 0, 0, 0, 0
obs, _ = env.reset(seed=seed)
ref, _ = twin.reset(seed=seed)
differing += int(not np.array_equal(obs, ref))
for t, a in enumerate(actions):
    obs, reward, terminated, truncated, info = env.step(a)
    ref, ref_reward, ref_terminated, _, _ = twin.step(a.astype(np.float64))
    differing += int(not np.array_equal(obs, ref) or reward != ref_reward
                     or terminated != ref_terminated)
    truncations += int(truncated)
    if terminated or truncated:
        seed += 1
        resets += 1
        obs, _ = env.reset(seed=seed)
        ref, _ = twin.reset(seed=seed)
        differing += int(not np.array_equal(obs, ref))
frame = env.render()
print(json.dumps({"steps": STEPS, "differing": differing, "resets": resets,
                  "truncations": truncations, "frame_shape": list(frame.shape),
                  "frame_dtype": str(frame.dtype), "frame_colours": len(np.unique(
                      frame.reshape(-1, 3), axis=0)),
                  "obs_space": str(env.observation_space), "act_space": str(env.action_space)}))
