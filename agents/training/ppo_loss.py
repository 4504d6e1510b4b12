"""ClipPPOLoss's losses over plain tensors: the PPO update without tensordict traffic.

TorchRL's ``ClipPPOLoss`` works on a tensordict per minibatch: it clones it,
looks keys up, builds the actor's distribution through its modules and
reduces every ``loss_*`` entry; with this suite's 64x64 networks that
bookkeeping costs several times the networks' own forward and backward
passes (``python benchmarks/ppo_update.py``). :class:`LeanClipPPOLoss`
computes the same three losses from the same modules on plain tensors, in
the same operations:

* the clipped surrogate ``-mean(min(r A, clip(r, 1-eps, 1+eps) A))`` with
  ``r = exp(log pi(a|s) - log pi_old(a|s))``, the advantage standardised per
  minibatch (mean, unbiased std clamped at float32 resolution) when asked;
* the critic's ``critic_coeff * mean((V(s) - target)^2)``;
* the entropy bonus ``-entropy_coeff * H``, H estimated from one
  reparameterised draw as TorchRL does for a ``TanhNormal`` (it has no closed
  form).

``tests/test_ppo_loss.py`` checks losses and gradients against ClipPPOLoss
on fixed batches.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F
from torchrl.modules import TanhNormal


class LeanClipPPOLoss(nn.Module):
  """The losses of ``ClipPPOLoss(actor, critic, ...)`` from tensors.

  Args:
    actor: a ``ProbabilisticActor`` over a ``TanhNormal`` (as
      :func:`agents.training.networks.build_networks` makes).
    critic: its ``ValueOperator``.
    clip_epsilon, entropy_coeff, critic_coeff, normalize_advantage: as ClipPPOLoss.
  """

  def __init__(self, actor, critic, clip_epsilon=0.2, entropy_coeff=0.0, critic_coeff=1.0,
               normalize_advantage=False):
    super().__init__()
    distribution = actor.module[1]
    if distribution.distribution_class is not TanhNormal:
      raise TypeError("LeanClipPPOLoss needs a TanhNormal actor, got "
                      f"{distribution.distribution_class.__name__}")
    self.actor = actor
    self.critic = critic
    self._policy_network = actor.module[0].module
    self._value_network = critic.module
    self._distribution_kwargs = dict(distribution.distribution_kwargs)
    epsilon = torch.tensor(float(clip_epsilon))
    self.register_buffer("_clip_low", (-epsilon).log1p())
    self.register_buffer("_clip_high", epsilon.log1p())
    self._entropy_coeff = float(entropy_coeff)
    self._critic_coeff = float(critic_coeff)
    self._normalize_advantage = bool(normalize_advantage)

  # Settings and networks, for an update that computes the same losses otherwise
  # (agents.training.analytic_update).

  @property
  def policy_network(self):
    return self._policy_network

  @property
  def value_network(self):
    return self._value_network

  @property
  def distribution_kwargs(self):
    return dict(self._distribution_kwargs)

  @property
  def clip_low(self):
    return self._clip_low

  @property
  def clip_high(self):
    return self._clip_high

  @property
  def entropy_coeff(self):
    return self._entropy_coeff

  @property
  def critic_coeff(self):
    return self._critic_coeff

  @property
  def normalize_advantage(self):
    return self._normalize_advantage

  def forward(self, observation, action, old_log_prob, advantage, value_target):
    """(loss_objective, loss_critic, loss_entropy) scalars for one minibatch.

    observation (B, n), action (B, 6), old_log_prob (B,), advantage (B, 1),
    value_target (B, 1); ``loss_entropy`` is 0 without an entropy bonus.
    """
    if self._normalize_advantage and advantage.numel() > 1:
      advantage = (advantage - advantage.mean()) / advantage.std().clamp_min(
          torch.finfo(torch.float).resolution)
    loc, scale = self._policy_network(observation)
    distribution = TanhNormal(loc, scale, **self._distribution_kwargs)
    log_weight = (distribution.log_prob(action) - old_log_prob).unsqueeze(-1)
    gain = log_weight.exp() * advantage
    clipped_gain = log_weight.clamp(self._clip_low, self._clip_high).exp() * advantage
    loss_objective = -torch.minimum(gain, clipped_gain).mean()
    value = self._value_network(observation)
    loss_critic = (self._critic_coeff * F.mse_loss(value_target, value, reduction="none")).mean()
    if self._entropy_coeff > 0:
      draw = distribution.rsample((1,))
      entropy = -distribution.log_prob(draw).mean(0)
      loss_entropy = (-self._entropy_coeff * entropy).mean()
    else:
      loss_entropy = torch.zeros(())
    return loss_objective, loss_critic, loss_entropy
