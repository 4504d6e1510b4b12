"""The PPO update with its gradients written out: no autograd graph per minibatch.

With this suite's 64x64 networks a minibatch step of ClipPPOLoss with
autograd is about a hundred small torch operations forward and as many
backward, each costing more in dispatch than in arithmetic
(``python benchmarks/ppo_update.py``). The losses
(:class:`agents.training.ppo_loss.LeanClipPPOLoss`, ClipPPOLoss's on plain tensors)
are simple enough to differentiate by hand:

* the clipped surrogate ``-mean(min(r A, clip(r, 1-eps, 1+eps) A))`` with
  ``r = exp(log pi(a|s) - log pi_old(a|s))``. Only the Gaussian part of the
  tanh-squashed policy's log-density depends on the weights: the pre-tanh
  value of a stored action and the tanh and affine log-Jacobians are
  constants of the batch, computed once per update as ``TanhNormal`` inverts
  the action. So ``d log pi / d loc = (u - loc) / sigma^2`` and
  ``d log pi / d log sigma = (u - loc)^2 / sigma^2 - 1``, with u the pre-tanh
  value;
* the critic's ``critic_coeff * mean((V(s) - target)^2)``;
* back through each MLP (linear layers and tanh, ReLU or ELU) by the chain
  rule, as matrix products of the layer inputs.

:class:`AnalyticUpdate` runs the epochs of ``ppo.loss=torchrl``'s update
this way. The minibatches are the ones TorchRL's ``SamplerWithoutReplacement``
draws when the minibatch size divides the batch: one ``randperm`` per epoch
from torch's generator, plus the one the sampler draws as its last pass runs
out (so the draw order, a second seed of a run, is the reference's). The
gradients are set on the same parameters, then ``clip_grad_norm_`` and the
same optimiser (so checkpoints and ``--resume`` carry over). The fixed
normaliser is applied to the batch once per update instead of in every
minibatch. Ties of the ``min`` split the gradient in half between its two
sides, as autograd does. ``tests/test_analytic_update.py`` checks the losses
and gradients against ``LeanClipPPOLoss`` with autograd and against
``ClipPPOLoss`` on fixed batches (float32 round-off: the sums run in another
order), and a whole update's weights against autograd's.
:class:`agents.training.compiled_update.CompiledUpdate`, the default
(``ppo.loss=compiled``), runs the same epochs in one numba call.

There is no entropy bonus: the tanh-squashed Gaussian's entropy has no
closed form, and TorchRL estimates it from a draw (``ppo.entropy_coeff``
above 0 needs ``ppo.loss=torchrl``).
"""

from __future__ import annotations

import torch
from torch import nn

from agents.training.networks import mlp_layers
from agents.training.sampling_policy import LOG_SQRT_TWO_PI, squash_log_jacobian

_DERIVATIVES = {
    # d act / d pre-activation, from the pre-activation a and the output h,
    # as autograd's backward formulas take them.
    "tanh": lambda a, h: 1.0 - h * h,
    "relu": lambda a, h: (h > 0).to(h.dtype),
    "elu": lambda a, h: torch.where(a > 0, torch.ones_like(a), a.exp()),
}


class _Network:
  """The linear layers and activation of an MLP, for forward and backward passes."""

  def __init__(self, mlp):
    layers, activation = mlp_layers(mlp)  # tanh, relu, elu or None (one layer)
    self.layers = layers
    self.activation = activation
    self._activate = {None: None, "tanh": torch.tanh, "relu": torch.relu,
                      "elu": nn.functional.elu}[activation]
    self._derivative = _DERIVATIVES.get(activation)

  def forward(self, x):
    """The output and the inputs and pre-activations of every layer."""
    inputs, pre = [], []
    for k, layer in enumerate(self.layers):
      inputs.append(x)
      a = torch.addmm(layer.bias, x, layer.weight.t())
      if k == len(self.layers) - 1:
        return a, inputs, pre
      pre.append(a)
      x = self._activate(a)

  def backward(self, grad_out, inputs, pre):
    """The gradients [(weight, bias)] for ``grad_out`` on the output."""
    grads = [None] * len(self.layers)
    grad = grad_out
    for k in range(len(self.layers) - 1, -1, -1):
      layer = self.layers[k]
      grads[k] = (grad.t().mm(inputs[k]), grad.sum(0))
      if k:
        grad = grad.mm(layer.weight) * self._derivative(pre[k - 1], inputs[k])
    return grads


class AnalyticUpdate:
  """The PPO update's epochs for ``loss_module`` with closed-form gradients.

  Args:
    loss_module: a :class:`~agents.training.ppo_loss.LeanClipPPOLoss` (its actor,
      critic, clip range, critic weight and advantage normalisation; its
      parameters are the optimiser's).
  """

  def __init__(self, loss_module):
    if loss_module.entropy_coeff > 0:
      raise ValueError("ppo.loss=compiled has no entropy bonus (the squashed Gaussian's entropy "
                       "has no closed form): set ppo.entropy_coeff=0 or ppo.loss=torchrl")
    policy = loss_module.policy_network
    if len(policy) != 3 or not hasattr(policy[2], "state_independent_scale"):
      raise TypeError("the analytic update needs a normaliser, MLP and state-independent scale")
    if policy[2].scale_mapping != "exp":
      raise TypeError(f"the analytic update needs the 'exp' scale mapping, got "
                      f"{policy[2].scale_mapping!r}")
    value = loss_module.value_network
    if len(value) != 2:
      raise TypeError("the analytic update needs a critic of normaliser and MLP")
    self._module = loss_module
    self._normalizers = (policy[0], value[0])  # the same module when shared (build_networks)
    self._actor = _Network(policy[1])
    self._critic = _Network(value[1])
    self._log_std = policy[2].state_independent_scale
    self._scale_floor = float(policy[2].scale_lb)
    bounds = loss_module.distribution_kwargs
    self._middle = (bounds["high"] + bounds["low"]) / 2
    self._half_range = (bounds["high"] - bounds["low"]) / 2
    self._parameters = list(loss_module.parameters())
    owned = {id(p) for layer in self._actor.layers + self._critic.layers
             for p in (layer.weight, layer.bias)} | {id(self._log_std)}
    if owned != {id(p) for p in self._parameters}:
      raise TypeError("the loss module's parameters are not the networks' layers and scale")

  def preimage(self, action):
    """(pre-tanh values (B, A), the log-Jacobian part of log pi (B,)) of stored
    actions, as ``TanhNormal.log_prob`` inverts them."""
    unit = (action - self._middle) / self._half_range
    limit = 1.0 - torch.finfo(action.dtype).resolution
    preimage = unit.clamp(-limit, limit).atanh()
    return preimage, -squash_log_jacobian(preimage, self._half_range.abs().log())

  def normalized(self, observation):
    """(the actor's input, the critic's input): the observation through each
    network's fixed normaliser (computed once when they share it)."""
    actor, critic = self._normalizers
    x = actor(observation)
    return x, (x if critic is actor else critic(observation))

  def log_prob(self, x, preimage, jacobian):
    """log pi (B,) of the stored actions under the actor's current weights."""
    loc, _, _ = self._actor.forward(x)
    scale = self._log_std.exp().clamp_min(self._scale_floor)
    offset = preimage - loc
    normal = -(offset * offset) / (2 * scale * scale) - scale.log() - LOG_SQRT_TWO_PI
    return jacobian + normal.sum(-1)

  def losses_and_gradients(self, x, x_critic, preimage, jacobian, old_log_prob, advantage,
                           value_target):
    """(objective, critic loss, {id(parameter): gradient}) of one minibatch of
    normalised observations ``x``, ``x_critic`` (B, n) from :meth:`normalized`;
    ``preimage``, ``jacobian`` from :meth:`preimage`; the rest as
    ``LeanClipPPOLoss.forward`` takes them."""
    module = self._module
    rows = x.shape[0]
    if module.normalize_advantage and advantage.numel() > 1:
      advantage = (advantage - advantage.mean()) / advantage.std().clamp_min(
          torch.finfo(torch.float).resolution)
    loc, inputs, pre = self._actor.forward(x)
    raw_scale = self._log_std.exp()
    scale = raw_scale.clamp_min(self._scale_floor)
    variance = scale * scale
    offset = preimage - loc
    normal = -(offset * offset) / (2 * variance) - scale.log() - LOG_SQRT_TWO_PI
    log_weight = (jacobian + normal.sum(-1) - old_log_prob).unsqueeze(-1)
    gain = log_weight.exp() * advantage
    clipped_log_weight = log_weight.clamp(module.clip_low, module.clip_high)
    clipped_gain = clipped_log_weight.exp() * advantage
    objective = -torch.minimum(gain, clipped_gain).mean()
    # d objective / d log_weight; a tie of the min splits its gradient in half.
    gain_share = (gain < clipped_gain).to(x.dtype) + 0.5 * (gain == clipped_gain).to(x.dtype)
    inside = ((log_weight >= module.clip_low) & (log_weight <= module.clip_high)).to(x.dtype)
    grad_log_weight = -(gain_share * gain + (1 - gain_share) * clipped_gain * inside) / rows
    grad_loc = grad_log_weight * offset / variance
    grad_log_std = ((grad_log_weight * (offset * offset / variance - 1.0)).sum(0)
                    * (raw_scale >= self._scale_floor).to(x.dtype))
    gradients = {id(self._log_std): grad_log_std}  # by parameter identity
    for layer, (weight, bias) in zip(self._actor.layers,
                                      self._actor.backward(grad_loc, inputs, pre)):
      gradients[id(layer.weight)], gradients[id(layer.bias)] = weight, bias
    value, inputs, pre = self._critic.forward(x_critic)
    error = value - value_target
    critic = (module.critic_coeff * (error * error)).mean()
    grad_value = (2.0 * module.critic_coeff / error.numel()) * error
    for layer, (weight, bias) in zip(self._critic.layers,
                                      self._critic.backward(grad_value, inputs, pre)):
      gradients[id(layer.weight)], gradients[id(layer.bias)] = weight, bias
    return objective, critic, gradients

  def columns(self, data):
    """The arguments of :meth:`losses_and_gradients` for all of ``data`` (see
    :meth:`run`)."""
    x, x_critic = self.normalized(data["observation"])
    preimage, jacobian = self.preimage(data["action"])
    return (x, x_critic, preimage, jacobian, data["action_log_prob"], data["advantage"],
            data["value_target"])

  def run(self, optimizer, data, epochs, minibatch_size, max_grad_norm):
    """The epochs of one update on ``data`` (a flat batch with observation,
    action, action_log_prob, advantage, value_target); returns
    [[objective, critic, entropy (0)]] per minibatch, as ClipPPOLoss's update.
    """
    with torch.no_grad():
      columns = self.columns(data)
      size = columns[0].shape[0]
      minibatch_size = min(minibatch_size, size)
      history = []
      for _ in range(epochs):
        order = torch.randperm(size)
        shuffled = [column[order] for column in columns]
        for start in range(0, size - minibatch_size + 1, minibatch_size):
          rows = slice(start, start + minibatch_size)
          objective, critic, gradients = self.losses_and_gradients(
              *(column[rows] for column in shuffled))
          for parameter in self._parameters:
            parameter.grad = gradients[id(parameter)]
          torch.nn.utils.clip_grad_norm_(self._parameters, max_grad_norm)
          optimizer.step()
          history.append(torch.stack([objective, critic, torch.zeros(())]))
      torch.randperm(size)  # the sampler's next pass, drawn as its last one runs out
    for parameter in self._parameters:
      parameter.grad = None
    return torch.stack(history).tolist()
