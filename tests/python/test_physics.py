"""pcid.PushTEnv: gymnasium's reset/step conventions over pcid's PushT physics."""

import numpy as np
import pytest

import pcid


def test_reset_gives_the_reference_draws_and_wraps_the_angle():
    env = pcid.PushTEnv()
    obs, info = env.reset(seed=3)
    assert obs.shape == (5,) and obs.dtype == np.float64
    drawn = pcid.reset_state(3)
    rs = np.random.RandomState(seed=3)
    expected = [rs.randint(50, 450), rs.randint(50, 450), rs.randint(100, 400),
                rs.randint(100, 400), rs.randn() * 2 * np.pi - np.pi]
    assert drawn.tolist() == expected
    assert np.allclose(obs[:2], drawn[:2])          # the pusher is where it was set
    assert 0.0 <= obs[4] < 2 * np.pi                # gym-pusht's wrapped angle
    assert np.isclose(env.state[4] % (2 * np.pi), obs[4])
    assert info["is_success"] is False


def test_step_returns_gymnasium_five_tuple_and_truncates():
    env = pcid.PushTEnv(max_episode_steps=3)
    env.reset(seed=0)
    for i in range(3):
        obs, reward, terminated, truncated, info = env.step(np.array([256.0, 256.0]))
        assert obs.shape == (5,)
        assert 0.0 <= reward <= 1.0
        assert np.isclose(reward, min(info["coverage"] / 0.95, 1.0))
        assert terminated == (info["coverage"] > 0.95)
        assert truncated == (i == 2)


def test_pusher_follows_its_goal_and_block_rests_without_contact():
    env = pcid.PushTEnv()
    env.reset(options={"reset_to_state": [80.0, 80.0, 350.0, 350.0, 0.4]})
    before = env.state
    for _ in range(30):
        _, _, _, _, info = env.step([120.0, 90.0])
        assert not info["block_touched"]
    after = env.state
    assert np.allclose(after[:2], [120.0, 90.0], atol=0.5)
    assert np.array_equal(after[2:], before[2:])


def test_goal_pose_is_full_coverage():
    env = pcid.PushTEnv()
    env.reset(options={"reset_to_state": [60.0, 60.0, 256.0, 256.0, np.pi / 4]})
    assert env.coverage() == pytest.approx(1.0, abs=1e-12)
    assert env.success()
    assert len(env.block_polygons()) == 2 and env.goal_polygons()[0].shape == (4, 2)


def test_bad_input_raises_value_error():
    env = pcid.PushTEnv()
    env.reset(seed=1)
    with pytest.raises(ValueError):
        env.step([1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        env.step([np.nan, 2.0])
    with pytest.raises(ValueError):
        env.set_state([1.0, 2.0])
    with pytest.raises(ValueError):
        env.reset(seed=-1)
    with pytest.raises(ValueError):
        pcid.PushTEnv(block_scale=0.0)
