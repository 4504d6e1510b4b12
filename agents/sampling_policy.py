"""The actor's action sampling for data collection, in plain tensor operations.

TorchRL's ``ProbabilisticActor`` builds a ``TanhNormal`` distribution object
(transforms, shape checks) at every call; with a 64x64 network that costs
several times the network itself (``python benchmarks/torchrl_overhead.py``).
While collecting, only one thing is asked of it: draw an action and score it.
:class:`SamplingPolicy` does exactly that with the same operations in the
same order on the actor's own network and writes the same keys (``loc``,
``scale``, ``action``, ``action_log_prob``): given the same generator state it
returns bit for bit what the actor returns (``tests/test_sampling_policy.py``).
Under any exploration type other than RANDOM it simply calls the actor.
Training still scores actions with the actor's ``TanhNormal``.
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModuleBase
from torch import distributions as D
from torch.nn import functional as F
from torchrl.envs.utils import ExplorationType, exploration_type
from torchrl.modules import TanhNormal

_LOG_TWO = math.log(2.0)


class SamplingPolicy(TensorDictModuleBase):
  """``actor`` (a ``ProbabilisticActor`` over a ``TanhNormal``, as
  :func:`agents.networks.build_networks` makes) with its random draw inlined."""

  def __init__(self, actor):
    super().__init__()
    network_module, distribution_module = actor.module[0], actor.module[1]
    if distribution_module.distribution_class is not TanhNormal:
      raise TypeError("SamplingPolicy needs a TanhNormal actor, got "
                      f"{distribution_module.distribution_class.__name__}")
    self.actor = actor  # the only registered module: parameters and weight sync as the actor's
    self.in_keys = list(network_module.in_keys)
    self.out_keys = list(network_module.out_keys) + list(distribution_module.out_keys)
    bounds = distribution_module.distribution_kwargs
    self.register_buffer("_middle", (bounds["high"] + bounds["low"]) / 2)
    self.register_buffer("_half_range", (bounds["high"] - bounds["low"]) / 2)

  def forward(self, tensordict):
    if exploration_type() is not ExplorationType.RANDOM:
      return self.actor(tensordict)
    (observation_key,), network = self.in_keys, self.actor.module[0].module
    loc, scale = network(tensordict.get(observation_key))
    # TanhNormal.rsample_and_log_prob: a reparameterised Normal draw, the
    # safe tanh (clamped one resolution inside +-1), the affine map to the
    # bounds; log|det J| of tanh and of the affine map, summed over the action.
    base = D.Normal(loc, scale, validate_args=False)
    preimage = base.rsample()
    limit = 1.0 - torch.finfo(preimage.dtype).resolution
    action = self._middle + self._half_range * preimage.tanh().clamp(-limit, limit)
    tanh_term = 2.0 * (_LOG_TWO - preimage - F.softplus(-2.0 * preimage))
    affine_term = torch.abs(self._half_range).log().expand(preimage.shape)
    log_prob = base.log_prob(preimage).sum(-1) - (tanh_term + affine_term).sum(-1)
    for key, value in zip(self.out_keys, (loc, scale, action, log_prob)):
      tensordict.set(key, value)
    return tensordict
