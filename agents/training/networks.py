"""Actor and critic of the paper: MLPs with two hidden layers of 64 units
(the critic's layers may be set apart from the actor's: ``network.critic_hidden``).

Both start with the same fixed observation normaliser, saved with the
weights: fixed physical scales (:mod:`agents.training.observation_scales`, the
default) or statistics estimated once from random-action rollouts.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torch.nn import functional as F
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}


CLIP = 10.0  # normalised inputs are clipped to +-CLIP


class ObservationNormalizer(nn.Module):
  """(y - loc) / scale clipped to +-10, with y = log(1 + x) where ``log_mask``
  is set and y = x elsewhere; all three are buffers (saved, not trained)."""

  def __init__(self, size):
    super().__init__()
    self.register_buffer("loc", torch.zeros(size))
    self.register_buffer("scale", torch.ones(size))
    self.register_buffer("log_mask", torch.zeros(size, dtype=torch.bool))

  def set_statistics(self, observations, min_std=1e-2):
    """Mean and spread of observed rows (no log compression)."""
    observations = torch.as_tensor(observations, dtype=torch.float32)
    self.log_mask.zero_()
    self.loc.copy_(observations.mean(0))
    self.scale.copy_(observations.std(0).clamp_min(min_std))

  def set_physical_scales(self, log_mask, loc, scale):
    """Fixed per-input scales (:func:`agents.training.observation_scales.physical_statistics`)."""
    if log_mask.shape != self.loc.shape:
      raise ValueError(f"physical scales cover {log_mask.shape[0]} inputs, the observation "
                       f"has {self.loc.shape[0]}")
    self.log_mask.copy_(log_mask)
    self.loc.copy_(loc)
    self.scale.copy_(scale)

  def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
    # Checkpoints from before log compression have no mask: none was applied.
    state_dict.setdefault(prefix + "log_mask", torch.zeros_like(self.log_mask))
    super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

  def forward(self, observation):
    compressed = torch.where(self.log_mask, torch.log1p(observation.clamp_min(0.0)), observation)
    return ((compressed - self.loc) / self.scale).clamp(-CLIP, CLIP)


def mlp_layers(mlp):
  """(linear layers, activation name or None) of a TorchRL ``MLP`` of linear
  layers and one kind of activation (:data:`_ACTIVATIONS`); TypeError otherwise."""
  names = {cls: name for name, cls in _ACTIVATIONS.items()}
  linears, activations = [], set()
  for module in mlp:
    if isinstance(module, nn.Linear):
      linears.append(module)
    elif type(module) in names:
      activations.add(names[type(module)])
    else:
      raise TypeError(f"the MLP holds a {type(module).__name__}")
  if len(activations) > 1:
    raise TypeError("the MLP mixes activations")
  return linears, (activations.pop() if activations else None)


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
                   initial_std=1.0, critic_hidden=None):
  """(actor, critic, normalizer) for the paper's PPO; the critic's hidden
  layers are ``critic_hidden`` where given, else the actor's ``hidden``."""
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
      MLP(in_features=observation_size, out_features=1,
          num_cells=list(hidden if critic_hidden is None else critic_hidden),
          activation_class=act))
  critic = ValueOperator(value_net, in_keys=["observation"])
  return actor, critic, normalizer


# Each activation module's own function, called as its forward calls it.
_ACTIVATION_FUNCTIONS = {nn.Tanh: lambda module: torch.tanh,
                         nn.ReLU: lambda module: torch.relu,
                         nn.ELU: lambda module: lambda x: F.elu(x, module.alpha)}


def _layer_functions(mlp):
  """Each layer of a TorchRL ``MLP`` (linear layers and activations) as the
  function its forward calls, bound to the layer's own tensors (not copies,
  so that weights changed in place are seen)."""
  functions = []
  for module in mlp:
    if isinstance(module, nn.Linear):
      functions.append(lambda x, w=module.weight, b=module.bias: F.linear(x, w, b))
    elif type(module) in _ACTIVATION_FUNCTIONS:
      functions.append(_ACTIVATION_FUNCTIONS[type(module)](module))
    else:
      raise TypeError(f"the MLP holds a {type(module).__name__}")
  return functions


class DeterministicAction:
  """The action an actor of :func:`build_networks` takes in its deterministic
  mode (the squashed mean), without TorchRL's per-call distribution: the
  normaliser and MLP, then TanhNormal's deterministic sample written out
  (its safe tanh, ``tanh(x)`` clamped to 1 - float32 resolution, then the
  affine map onto the action bounds), op for op, so the same float32 result
  bit for bit (``tests/test_batched_trials.py``) at a fraction of the time: the
  distribution's construction, its log-probability and the autograd
  function around its tanh dominate an actor call. The normaliser and the
  layers are called as the functions their modules' forwards call, on the
  same tensors, without the modules' call machinery (which took about two
  thirds of a one-observation call: docs/evaluation.md).

  ``action = DeterministicAction(actor)(observation)``, observation a
  float32 tensor of the actor's input size (or a batch of them)."""

  def __init__(self, actor):
    policy_net = actor.module[0].module  # Sequential(normaliser, MLP, scale)
    self._normalize = policy_net[0].forward
    self._layers = _layer_functions(policy_net[1])
    probabilistic = actor.module[1]
    if probabilistic.distribution_class is not TanhNormal:
      raise TypeError(f"a TanhNormal actor is needed, got {probabilistic.distribution_class}")
    low = probabilistic.distribution_kwargs["low"]
    high = probabilistic.distribution_kwargs["high"]
    self._centre, self._half_range = (high + low) / 2, (high - low) / 2
    self._limit = 1.0 - torch.finfo(torch.float32).resolution

  def __call__(self, observation):
    with torch.no_grad():
      x = self._normalize(observation)
      for layer in self._layers:
        x = layer(x)
      squashed = x.tanh().clamp(-self._limit, self._limit)
      return self._centre + self._half_range * squashed
