"""The compiled draw gives SamplingPolicy.sample's numbers within float32 round-off."""

import numpy as np
import pytest
import torch
from torch import nn

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.compiled_draw import CompiledDraw
from agents.training.config import load_config
from agents.training.networks import build_networks
from agents.training.observation_scales import physical_statistics
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import GraspEnv

TASK = {"task": "train", "task_kwargs": {"mount": "floating"}}


def _policy(hidden=(64, 64), activation="tanh", initial_std=0.6, seed=0):
  torch.manual_seed(seed)
  probe = GraspEnv(**TASK)
  actor, _, normalizer = build_networks(probe.observation_spec["observation"].shape[-1],
                                        probe.action_spec, hidden=hidden, activation=activation,
                                        initial_std=initial_std)
  normalizer.set_physical_scales(*physical_statistics())
  return SamplingPolicy(actor)


def _observations(rows, spread, seed=0):
  """Rows of the paper's state: positions and angles around 0, forces >= 0 (log inputs)."""
  generator = np.random.default_rng(seed)
  observation = generator.normal(size=(rows, 17)) * spread
  observation[:, 10:] = np.abs(observation[:, 10:]) * 100.0  # contact forces, N
  return observation


def _both(policy, observation, seed=5):
  torch.manual_seed(seed)
  with torch.no_grad():
    expected = [value.numpy() for value in
                policy.sample(torch.as_tensor(observation, dtype=torch.float32))]
  state = torch.get_rng_state()
  torch.manual_seed(seed)
  got = CompiledDraw(policy)(observation)
  assert torch.equal(torch.get_rng_state(), state)  # the same draws from torch's generator
  return expected, got


@pytest.mark.parametrize("rows", [1, 8, 300])
@pytest.mark.parametrize("spread", [0.1, 1.0, 30.0])  # 30: inputs clipped, tanh saturated
def test_the_draw_matches_the_samplers_within_round_off(rows, spread):
  expected, got = _both(_policy(), _observations(rows, spread))
  for name, want, have in zip(("loc", "scale", "action", "log_prob"), expected, got):
    assert have.shape == want.shape and have.dtype == np.float32, name
    np.testing.assert_allclose(have, want, rtol=2e-5, atol=2e-5, err_msg=name)


@pytest.mark.parametrize("hidden, activation", [((32,), "relu"), ((64, 48, 16), "elu"),
                                                ((), "tanh")])
def test_other_widths_and_activations(hidden, activation):
  expected, got = _both(_policy(hidden, activation, initial_std=1.3), _observations(16, 1.0))
  for want, have in zip(expected, got):
    np.testing.assert_allclose(have, want, rtol=2e-5, atol=2e-5)


def test_the_shipped_policy():
  actor, _ = make_agent(load_config(), SHIPPED_CHECKPOINT)
  expected, got = _both(SamplingPolicy(actor), _observations(64, 0.5))
  for want, have in zip(expected, got):
    np.testing.assert_allclose(have, want, rtol=2e-5, atol=2e-5)


def test_weights_copied_into_the_policy_are_drawn_with():
  policy, other = _policy(seed=0), _policy(seed=1)
  draw = CompiledDraw(policy)
  observation = _observations(4, 1.0)
  torch.manual_seed(0)
  before = [value.copy() for value in draw(observation)]
  with torch.no_grad():
    for into, value in zip(policy.state_dict().values(), other.state_dict().values()):
      into.copy_(value)
  torch.manual_seed(0)
  after = draw(observation)
  assert not np.allclose(before[0], after[0])
  torch.manual_seed(0)
  expected = CompiledDraw(other)(observation)
  for want, have in zip(expected, after):
    np.testing.assert_array_equal(have, want)


def test_an_unsupported_network_is_refused_with_the_reason():
  policy = _policy()
  policy.network[1][1] = nn.Sigmoid()
  with pytest.raises(TypeError, match="cannot run this policy: the MLP holds a Sigmoid"):
    CompiledDraw(policy)
