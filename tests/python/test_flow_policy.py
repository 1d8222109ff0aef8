"""The flow-matching chunk policy from Python (pcid.FlowPolicy): a model file loads, its samples
have the documented shape, repeat for the same inputs, and equal an independent NumPy
reimplementation of the sampler (the MLP, the Euler steps, the DCT basis, the standardizations)
given the same noise; bad inputs are ValueErrors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pcid

K, B, HIDDEN = 6, 3, 7
CONDITIONS, TIME_FEATURES = 10, 5


def _model(rng: np.random.Generator, coordinates: int = 2) -> dict:
    dims = coordinates * B
    inputs = CONDITIONS + dims + TIME_FEATURES
    n = (inputs + 1) * HIDDEN + (HIDDEN + 1) * dims + inputs * dims
    return {
        "format": "pcid.flow_policy", "version": 1, "chunk": K, "coefficients": B, "steps": 4,
        "samples": 3, "seed": 12345, "noise_scale": 0.8,
        "architecture": {"inputs": inputs, "hidden": [HIDDEN], "outputs": dims,
                         "activation": "silu", "linear_skip": True},
        "theta": (0.3 * rng.standard_normal(n)).tolist(),
        "condition_mean": rng.uniform(-1, 1, CONDITIONS).tolist(),
        "condition_scale": rng.uniform(50, 150, CONDITIONS).tolist(),
        "sample_mean": rng.uniform(-5, 5, dims).tolist(),
        "sample_scale": rng.uniform(5, 20, dims).tolist(),
    }


def _velocity(m: dict, x: np.ndarray) -> np.ndarray:
    """The MLP of predictors/mlp.h on one input column: W_1, b_1, W_2, b_2, then S (column-major)."""
    a = m["architecture"]
    theta = np.asarray(m["theta"])
    i, h, o = a["inputs"], a["hidden"][0], a["outputs"]
    w1 = theta[: i * h].reshape(i, h).T
    b1 = theta[i * h: i * h + h]
    off = i * h + h
    w2 = theta[off: off + h * o].reshape(h, o).T
    b2 = theta[off + h * o: off + h * o + o]
    s = theta[off + h * o + o:].reshape(i, o).T
    pre = w1 @ x + b1
    hidden = pre / (1.0 + np.exp(-pre))  # SiLU
    return w2 @ hidden + b2 + s @ x


def _reference_sample(m: dict, observation, last_goal, noise) -> np.ndarray:
    """The sample in data units' offsets, (K, C): column i is coordinate i over the chunk."""
    p, b, theta = observation[:2], observation[2:4], observation[4]
    c, s = np.cos(theta), np.sin(theta)
    d = p - b
    phi = np.array([*p, *b, c, s, c * d[0] + s * d[1], -s * d[0] + c * d[1], *(last_goal - p)])
    cond = (phi - m["condition_mean"]) / m["condition_scale"]
    x = noise.copy()
    h = 1.0 / m["steps"]
    for step in range(m["steps"]):
        t = step * h
        tau = [t, np.sin(np.pi * t), np.cos(np.pi * t), np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)]
        x = x + h * _velocity(m, np.concatenate([cond, x, tau]))
    sample = np.asarray(m["sample_mean"]) + np.asarray(m["sample_scale"]) * x
    k = np.arange(K)[:, None]
    j = np.arange(B)[None, :]
    q = np.sqrt(np.where(j == 0, 1.0, 2.0) / K) * np.cos(np.pi * (k + 0.5) * j / K)
    return np.stack([q @ sample[i * B:(i + 1) * B] for i in range(len(sample) // B)], axis=1)


def _reference_chunk(m: dict, observation, last_goal, noise) -> np.ndarray:
    return _reference_sample(m, observation, last_goal, noise)[:, :2] + observation[:2]


@pytest.fixture()
def model_file(tmp_path):
    m = _model(np.random.default_rng(4))
    path = tmp_path / "run1.flow_policy.json"
    path.write_text(json.dumps(m))
    return path, m


def test_samples_have_the_documented_shape_and_repeat(model_file):
    path, _ = model_file
    policy = pcid.FlowPolicy(str(path))
    assert (policy.chunk, policy.samples, policy.steps, policy.coefficients) == (K, 3, 4, B)
    obs = np.array([200.0, 210.0, 250.0, 260.0, 0.7])
    a = policy.sample(obs, np.array([205.0, 212.0]), samples=5)
    assert a.shape == (5, K, 2) and a.dtype == np.float64
    np.testing.assert_array_equal(a, policy.sample(obs, [205.0, 212.0], samples=5))
    np.testing.assert_array_equal(a[:1], policy.sample(obs, [205.0, 212.0], samples=1))
    assert not np.array_equal(a[0], a[1])
    # No last goal: the pusher's own position stands in for it.
    np.testing.assert_array_equal(policy.sample(obs), policy.sample(obs, obs[:2]))


def test_samples_equal_a_numpy_reimplementation(model_file):
    path, m = model_file
    obs = np.array([180.0, 300.0, 240.0, 250.0, -0.4])
    goal = np.array([186.0, 297.0])
    # The noise is drawn inside the policy; with a negligible noise scale every draw is ~0, so
    # the chunk is the flow's map from zero noise, which the reference computes independently.
    m_small = dict(m, noise_scale=1e-300)
    small_path = path.with_name("small.flow_policy.json")
    small_path.write_text(json.dumps(m_small))
    got = pcid.FlowPolicy(str(small_path)).sample(obs, goal)[0]
    want = _reference_chunk(m, obs, goal, np.zeros(2 * B))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert np.abs(got - obs[:2]).max() > 1.0  # the map moves the goals: not a trivial comparison


def test_joint_samples_carry_their_states(tmp_path):
    """Joint mode: each sample is 7 coordinates (the goal, then the next state's offsets)."""
    m = dict(_model(np.random.default_rng(9), coordinates=7), joint=True, noise_scale=1e-300)
    path = tmp_path / "joint.flow_policy.json"
    path.write_text(json.dumps(m))
    policy = pcid.FlowPolicy(str(path))
    assert policy.joint
    obs = np.array([180.0, 300.0, 240.0, 250.0, -0.4])
    goal = np.array([186.0, 297.0])
    states = policy.sample_states(obs, goal, samples=2)
    assert states.shape == (2, K + 1, 5)
    np.testing.assert_array_equal(states[0, 0], obs)
    offsets = _reference_sample(m, obs, goal, np.zeros(7 * B))
    np.testing.assert_allclose(states[0, 1:], offsets[:, 2:] + obs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(policy.sample(obs, goal)[0], offsets[:, :2] + obs[:2], rtol=0,
                               atol=1e-9)


def test_bad_inputs_are_value_errors(model_file, tmp_path):
    path, m = model_file
    policy = pcid.FlowPolicy(str(path))
    with pytest.raises(ValueError, match="observation"):
        policy.sample(np.zeros(4))
    with pytest.raises(ValueError, match="last_goal"):
        policy.sample(np.zeros(5), np.array([1.0, np.nan]))
    with pytest.raises(ValueError, match="samples"):
        policy.sample(np.zeros(5), samples=0)
    with pytest.raises(ValueError, match="goals only"):
        policy.sample_states(np.zeros(5))
    with pytest.raises(ValueError):
        pcid.FlowPolicy(str(tmp_path / "missing.json"))
    bad = dict(m, coefficients=B + 1)
    bad_path = tmp_path / "bad.json"
    bad_path.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="flow policy"):
        pcid.FlowPolicy(str(bad_path))
