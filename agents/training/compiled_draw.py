"""The collection policy's draw as one compiled call over NumPy arrays.

In a collector worker the policy is called once per control step for all of
the worker's worlds, between two physics calls that leave its caches cold;
as some forty small torch operations (the normaliser, the MLP, the Gaussian
draw, the tanh and affine maps and their log-densities), it costs about as
much per world as the task's own code (``python benchmarks/worker_profile.py``).
:class:`CompiledDraw` runs the same computation in one numba call, in
float32 as torch does, on NumPy views of the policy's own parameters (so a
weight copy into the policy is seen at the next call). Only the standard
normal noise still comes from torch's generator, one call per step, so a
worker draws the noise it would draw with :meth:`SamplingPolicy.sample`.

Rounding differs from torch's (another summation order in the matrix
products, libm's tanh, exp and log1p): ``loc``, ``scale``, the action and
its log-probability agree with :meth:`SamplingPolicy.sample` within
float32 round-off for the same noise (``tests/test_compiled_draw.py``), not
bit for bit. PPO scores the recorded action with the actor itself, so the
ratio of the first epoch is 1 within that round-off.

Networks of :func:`agents.training.networks.build_networks` with any hidden sizes and
a tanh, ReLU or ELU activation are supported; another network is
refused with the reason (TypeError).
"""

from __future__ import annotations

import os

import numba
import numpy as np
import torch
from torchrl.modules import MLP

from agents.training.networks import CLIP, ObservationNormalizer, mlp_layers
from agents.training.sampling_policy import LOG_SQRT_TWO_PI, LOG_TWO
from graspsuite import numba_cache

# The kernels here read constants of other agents/ modules: stamp them with all of agents/.
numba_cache.stamp_package(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

_ACTIVATION_CODES = {"tanh": 0, None: 0, "relu": 1, "elu": 2}  # None: one layer, unused
_CLIP = float(CLIP)
# One float32 resolution inside +-1, as TanhNormal's safe tanh clamps.
_TANH_LIMIT = np.float32(1.0 - torch.finfo(torch.float32).resolution)


@numba.njit(cache=True, nogil=True)
def _activate(value, code):
  if code == 0:
    return np.tanh(value)
  if code == 1:
    return max(value, np.float32(0.0))
  return value if value > 0 else np.expm1(value)


@numba.njit(cache=True, nogil=True)
def _softplus(value):
  # torch's softplus (beta 1, threshold 20): linear above the threshold.
  return value if value > 20.0 else np.log1p(np.exp(value))


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _dot(row, vector, width):
  # Reassociated so that the sum vectorises: another rounding than torch's
  # matrix product, which sums in its own blocked order anyway.
  total = np.float32(0.0)
  for i in range(width):
    total += row[i] * vector[i]
  return total


@numba.njit(cache=True, nogil=True)
def _draw(observation, noise, log_mask, centre, spread, weights, biases, activation, log_std,
          scale_floor, middle, half_range, log_half_range, loc, scale, action, log_prob):
  rows, inputs = observation.shape
  actions = noise.shape[1]
  widest = inputs
  for bias in biases:
    widest = max(widest, bias.shape[0])
  layer_in = np.empty(widest, dtype=np.float32)
  layer_out = np.empty(widest, dtype=np.float32)
  clip = np.float32(_CLIP)
  std = np.empty(actions, dtype=np.float32)
  affine = np.float32(0.0)
  for j in range(actions):
    std[j] = max(np.exp(log_std[j]), scale_floor)
    affine += log_half_range[j]
  last = len(weights) - 1
  for r in range(rows):
    for i in range(inputs):
      value = np.float32(observation[r, i])
      if log_mask[i]:
        value = np.log1p(max(value, np.float32(0.0)))
      value = (value - centre[i]) / spread[i]
      layer_in[i] = min(max(value, -clip), clip)
    width = inputs
    for k, matrix in enumerate(weights):
      bias = biases[k]
      for o in range(matrix.shape[0]):
        total = _dot(matrix[o], layer_in, width) + bias[o]
        layer_out[o] = total if k == last else _activate(total, activation)
      width = matrix.shape[0]
      for o in range(width):
        layer_in[o] = layer_out[o]
    normal_sum = np.float32(0.0)
    jacobian_sum = np.float32(0.0)
    for j in range(actions):
      mean, sigma = layer_in[j], std[j]
      preimage = mean + noise[r, j] * sigma
      squashed = min(max(np.tanh(preimage), -_TANH_LIMIT), _TANH_LIMIT)
      loc[r, j] = mean
      scale[r, j] = sigma
      action[r, j] = middle[j] + half_range[j] * squashed
      deviation = preimage - mean
      normal_sum += (-(deviation * deviation) / (np.float32(2.0) * sigma * sigma)
                     - np.log(sigma) - np.float32(LOG_SQRT_TWO_PI))
      jacobian_sum += np.float32(2.0) * (np.float32(LOG_TWO) - preimage
                                         - _softplus(np.float32(-2.0) * preimage))
    log_prob[r] = normal_sum - (jacobian_sum + affine)



def _numpy(tensor):
  """A NumPy view of a CPU tensor's storage (a copy into the tensor shows in it)."""
  return tensor.detach().numpy()


def _layers(network):
  """(normalizer, linear layers, activation code, scale module) of a
  build_networks policy network, or a string saying why it is not one."""
  modules = list(network)
  if len(modules) != 3 or not isinstance(modules[0], ObservationNormalizer) or not isinstance(
      modules[1], MLP):
    return "the policy network is not normaliser, MLP, state-independent scale"
  try:
    linears, activation = mlp_layers(modules[1])
  except TypeError as error:
    return str(error)
  if modules[2].scale_mapping != "exp":
    return f"the scale mapping is {modules[2].scale_mapping!r}, not 'exp'"
  if any(p.dtype != torch.float32 for p in network.parameters()):
    return "the network is not float32"
  return modules[0], linears, _ACTIVATION_CODES[activation], modules[2]


class CompiledDraw:
  """:meth:`SamplingPolicy.sample` for NumPy observations in one compiled call.

  Args:
    policy: a :class:`~agents.training.sampling_policy.SamplingPolicy` of a network
      made by :func:`agents.training.networks.build_networks`.

  Calling it with an (N, inputs) observation array returns (loc, scale,
  action, log_prob) as float32 arrays of shapes (N, A), (N, A), (N, A), (N,);
  they are reused by the next call of the same N.
  """

  def __init__(self, policy):
    layers = _layers(policy.network)
    if isinstance(layers, str):
      raise TypeError(f"CompiledDraw cannot run this policy: {layers}")
    normalizer, linears, self._activation, scale_module = layers
    self._log_mask = _numpy(normalizer.log_mask)
    self._centre, self._spread = _numpy(normalizer.loc), _numpy(normalizer.scale)
    self._weights = tuple(_numpy(layer.weight) for layer in linears)
    self._biases = tuple(_numpy(layer.bias) for layer in linears)
    self._log_std = _numpy(scale_module.state_independent_scale)
    self._scale_floor = np.float32(scale_module.scale_lb)
    self._middle, self._half_range = _numpy(policy._middle), _numpy(policy._half_range)  # pylint: disable=protected-access
    self._log_half_range = _numpy(policy._log_half_range)  # pylint: disable=protected-access
    self._actions = self._biases[-1].shape[0]
    self._out = None

  def __call__(self, observation):
    observation = np.ascontiguousarray(observation, dtype=np.float64)
    rows = observation.shape[0]
    if self._out is None or self._out[0].shape[0] != rows:
      self._out = (np.empty((rows, self._actions), np.float32),
                   np.empty((rows, self._actions), np.float32),
                   np.empty((rows, self._actions), np.float32), np.empty(rows, np.float32))
    noise = torch.empty((rows, self._actions)).normal_().numpy()
    _draw(observation, noise, self._log_mask, self._centre, self._spread, self._weights,
          self._biases, self._activation, self._log_std, self._scale_floor, self._middle,
          self._half_range, self._log_half_range, *self._out)
    return self._out
