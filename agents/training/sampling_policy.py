"""The actor's action sampling for data collection, in plain tensor operations.

TorchRL's ``ProbabilisticActor`` builds a ``TanhNormal`` distribution object
(transforms, shape checks) at every call; with a 64x64 network that costs
several times the network itself (``python benchmarks/torchrl_overhead.py``).
While collecting, only one thing is asked of it: draw an action and score it.
:class:`SamplingPolicy` does exactly that with the same operations in the
same order on the actor's own network and writes the same keys (``loc``,
``scale``, ``action``, ``action_log_prob``): given the same generator state it
returns bit for bit what the actor returns (``tests/test_sampling_policy.py``).
The Gaussian's draw and log-density are written out as ``torch.distributions.Normal``
computes them, without the object, and the affine map's constant log-Jacobian
is computed once; :meth:`SamplingPolicy.sample` gives the four tensors
without a tensordict (the lean collector's workers call it).
Under any exploration type other than RANDOM it simply calls the actor.
Training still scores actions with the actor's ``TanhNormal``.
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModuleBase
from torch.nn import functional as F
from torchrl.envs.utils import ExplorationType, exploration_type
from torchrl.modules import TanhNormal

LOG_TWO = math.log(2.0)  # as TanhTransform's log-Jacobian takes it
LOG_SQRT_TWO_PI = math.log(math.sqrt(2 * math.pi))  # as Normal.log_prob subtracts it


def squash_log_jacobian(preimage, log_half_range):
  """log|det J| of the tanh and the affine map to the bounds at the pre-tanh
  ``preimage`` (..., A), summed over the action: what TanhNormal subtracts
  from the Gaussian's log-density."""
  tanh_term = 2.0 * (LOG_TWO - preimage - F.softplus(-2.0 * preimage))
  return (tanh_term + log_half_range).sum(-1)


class SamplingPolicy(TensorDictModuleBase):
  """``actor`` (a ``ProbabilisticActor`` over a ``TanhNormal``, as
  :func:`agents.training.networks.build_networks` makes) with its random draw inlined."""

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
    # log|det J| of the affine map per action dimension: a constant of the bounds.
    self.register_buffer("_log_half_range", torch.abs(self._half_range).log(), persistent=False)

  @property
  def network(self):
    """The actor's network: observation to (loc, scale)."""
    return self.actor.module[0].module

  def sample(self, observation):
    """(loc, scale, action, action log-probability) of one draw for ``observation``."""
    loc, scale = self.network(observation)
    loc, scale = torch.broadcast_tensors(loc, scale)  # as Normal's broadcast_all
    # TanhNormal.rsample_and_log_prob: a reparameterised Normal draw, the
    # safe tanh (clamped one resolution inside +-1), the affine map to the
    # bounds; log|det J| of tanh and of the affine map, summed over the action.
    preimage = loc + torch.empty(loc.shape, dtype=loc.dtype).normal_() * scale
    limit = 1.0 - torch.finfo(preimage.dtype).resolution
    action = self._middle + self._half_range * preimage.tanh().clamp(-limit, limit)
    normal_log_prob = -((preimage - loc) ** 2) / (2 * scale**2) - scale.log() - LOG_SQRT_TWO_PI
    log_prob = normal_log_prob.sum(-1) - squash_log_jacobian(preimage, self._log_half_range)
    return loc, scale, action, log_prob

  def forward(self, tensordict):
    if exploration_type() is not ExplorationType.RANDOM:
      return self.actor(tensordict)
    (observation_key,) = self.in_keys
    for key, value in zip(self.out_keys, self.sample(tensordict.get(observation_key))):
      tensordict.set(key, value)
    return tensordict
