"""pcid/PushT-v0 through gymnasium.make: 1,000 random actions give the observations, rewards and
terminations of pcid.PushTEnv with the same seeds, step for step; the time limit is 300 steps;
gymnasium's own environment checker passes; render() gives gym-pusht's 680 x 680 RGB frame.
Runs in the interpreter of PCID_GYM_PUSHT_PYTHON (the gym-pusht virtual environment, which has
gymnasium); skips with a message where there is none."""

import json
import os
import subprocess

import pytest

import pcid

HERE = os.path.dirname(os.path.abspath(__file__))


def test_gymnasium_make_steps_as_the_cpp_environment():
    python = os.environ.get("PCID_GYM_PUSHT_PYTHON", "")
    if not os.path.exists(python):
        pytest.skip(f"{python or 'PCID_GYM_PUSHT_PYTHON'} does not exist (scripts/install-deps.sh "
                    "--gym makes an interpreter with gymnasium); skipping")
    env = dict(os.environ)
    package_root = os.path.dirname(os.path.dirname(os.path.abspath(pcid.__file__)))
    env["PYTHONPATH"] = os.pathsep.join([package_root, env.get("PYTHONPATH", "")])
    done = subprocess.run([python, os.path.join(HERE, "gymnasium_check.py")], capture_output=True,
                          text=True, timeout=600, env=env)
    if done.returncode == 77:
        pytest.skip(f"gymnasium is not installed for {python}; skipping")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["differing"] == 0
    assert summary["resets"] >= 3 and summary["truncations"] >= 1, summary
    assert summary["frame_shape"] == [680, 680, 3] and summary["frame_dtype"] == "uint8"
    assert summary["frame_colours"] >= 4, "white, goal, block, pusher (and the action's cross)"
    assert "(2,)" in summary["act_space"] and "float32" in summary["act_space"]
