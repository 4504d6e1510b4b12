"""Actor and critic of the paper: MLPs with two hidden layers of 64 units.

Both start with the same fixed observation normaliser, whose statistics are
estimated once from random-action rollouts and saved with the weights.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


class ObservationNormalizer(nn.Module):
  """(x - mean) / std, clipped to +-10; statistics are buffers (saved, not trained)."""

  def __init__(self, size):
    super().__init__()
    self.register_buffer("loc", torch.zeros(size))
    self.register_buffer("scale", torch.ones(size))

  def set_statistics(self, observations, min_std=1e-2):
    observations = torch.as_tensor(observations, dtype=torch.float32)
    self.loc.copy_(observations.mean(0))
    self.scale.copy_(observations.std(0).clamp_min(min_std))

  def forward(self, observation):
    return ((observation - self.loc) / self.scale).clamp(-10.0, 10.0)


def collect_normalizer_statistics(env, steps, seed=0):
  """Observations of ``steps`` random-action steps of a TorchRL env, (steps, n)."""
  generator = np.random.default_rng(seed)
  low = env.action_spec.space.low.numpy()
  high = env.action_spec.space.high.numpy()
  td = env.reset()
  observations = [td["observation"]]
  while len(observations) < steps:
    td["action"] = torch.as_tensor(generator.uniform(low, high), dtype=torch.float32)
    td = env.step(td)["next"]
    observations.append(td["observation"])
    if td["done"].item():
      td = env.reset()
      observations.append(td["observation"])
  return torch.stack(observations[:steps])


def build_networks(observation_size, action_spec, hidden=(64, 64), activation="tanh",
                   initial_std=1.0):
  """(actor, critic, normalizer) for the paper's PPO."""
  if activation not in _ACTIVATIONS:
    raise ValueError(f"unknown activation {activation!r}; valid: {', '.join(_ACTIVATIONS)}")
  act = _ACTIVATIONS[activation]
  action_size = action_spec.shape[-1]
  normalizer = ObservationNormalizer(observation_size)
  policy_net = nn.Sequential(
      normalizer,
      MLP(in_features=observation_size, out_features=action_size, num_cells=list(hidden),
          activation_class=act),
      AddStateIndependentNormalScale(action_size, scale_mapping="exp",
                                     init_value=float(np.log(initial_std))),
  )
  actor = ProbabilisticActor(
      TensorDictModule(policy_net, in_keys=["observation"], out_keys=["loc", "scale"]),
      in_keys=["loc", "scale"], spec=action_spec, distribution_class=TanhNormal,
      distribution_kwargs={"low": action_spec.space.low, "high": action_spec.space.high},
      return_log_prob=True)
  value_net = nn.Sequential(
      normalizer,
      MLP(in_features=observation_size, out_features=1, num_cells=list(hidden),
          activation_class=act))
  critic = ValueOperator(value_net, in_keys=["observation"])
  return actor, critic, normalizer
