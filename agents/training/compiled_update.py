"""The analytic PPO update's epochs as one compiled call.

:class:`~agents.training.analytic_update.AnalyticUpdate` writes the losses' gradients
out in closed form, so a minibatch step is some sixty small torch operations
(forward and backward through actor and critic, the clipped surrogate, the
gradient-norm clip, fused Adam). At this suite's network size each costs
more in dispatch than in arithmetic: a 4000-frame update of 10 epochs x 8
minibatches takes 0.11-0.14 s, of which the matrix products are about a
third (``python benchmarks/ppo_update.py``). :class:`CompiledUpdate` runs
all epochs in one numba call on a flat float32 copy of the parameters and
of Adam's moments: the same minibatches (the permutations still come from
torch's generator, one ``randperm`` per epoch), the same losses and
gradients, ``clip_grad_norm_``'s clip and Adam's rule, with the matrix
products in BLAS (held to one thread, see ``_BLAS``) and tanh in a
vectorising polynomial form (:func:`tanh_into`). The weights and moments are
copied back into the torch parameters and the optimiser's state afterwards,
so checkpoints, ``--resume`` and a later torch update see what the torch
update would leave. The same update takes 0.052-0.054 s, 2.5-2.6x less than
the analytic update's 0.133-0.139 s (docs/performance.md).

Rounding differs from the torch update's (other summation orders, libm's
exp and tanh): the losses, gradients and a whole update's weights agree with
:class:`AnalyticUpdate` within float32 round-off
(``tests/test_compiled_update.py``), not bit for bit.
"""

from __future__ import annotations

import collections
import os

import numba
import numpy as np
import scipy.linalg.cython_blas  # noqa: F401  (numba's np.dot calls it: loaded for _BLAS to find)
import torch
from threadpoolctl import ThreadpoolController

from agents.training.analytic_update import AnalyticUpdate
from agents.training.sampling_policy import LOG_SQRT_TWO_PI
from graspsuite import numba_cache

# The kernels here read constants of other agents/ modules: stamp them with all of agents/.
numba_cache.stamp_package(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# numba's np.dot calls scipy's OpenBLAS, whose default pool of one thread per
# core spins for about 0.1 s of CPU after each update (measured: 0.10 s of CPU
# in a 0.5 s sleep after it), taken from the collector's workers, for a 10 %
# faster update (0.047 against 0.052 s). The update holds it to one thread.
_BLAS = ThreadpoolController()
_ACTIVATION_CODES = {"tanh": 0, None: 0, "relu": 1, "elu": 2}  # None: one layer, unused
# torch.finfo(float32).resolution: the floor of the advantages' spread, as the lean loss.
_STD_FLOOR = float(torch.finfo(torch.float32).resolution)


# Kernels: numpy's error model (no zero-division branch), so that the
# elementwise loops vectorise; contraction into fused multiply-adds allowed.
_KERNEL = dict(cache=True, nogil=True, error_model="numpy",
               fastmath={"nnan", "ninf", "nsz", "contract"})

# tanh(x) for float32 without a libm call per element, so that the loop
# vectorises (numba's np.tanh is a scalar call: 15 ns an element, ten times
# torch's vectorised tanh, and the update takes 4 x 32 000 of them a
# minibatch). |x| < 0.3: the odd Taylor series to x^9 (next term < 1e-8
# relative); otherwise 1 - 2 / (e^(2|x|) + 1) with e^y = 2^n e^r,
# n = round(y / ln 2), r = y - n ln 2 in two parts (Cody and Waite), e^r by
# its Taylor series to r^7 (|r| <= ln 2 / 2: next term < 6e-9 relative) and
# 2^n built from its exponent bits; |x| from 20 on gives 1 (e^40 is far
# beyond float32's 2^24, and 2^58 within its exponent range).
# Within 2.6 ulp of tanh in float64 (numpy's float32 tanh: 1.4 ulp), checked
# on 3 million points in tests/test_compiled_update.py.
_LOG2E = np.float32(1.4426950408889634)
_LN2_HIGH = np.float32(0.693145751953125)  # ln 2 in its first 16 bits: n * this is exact
_LN2_LOW = np.float32(1.4286068203094173e-06)  # ln 2 - _LN2_HIGH
_TANH_SERIES_BELOW = np.float32(0.3)


@numba.njit(**_KERNEL)
def tanh_into(x, out, exponent_bits):
  """out[:] = tanh(x[:]) for flat float32 arrays; ``exponent_bits``: int32
  scratch of x's size."""
  f = np.float32
  for i in range(x.size):  # e^(2|x|) = 2^n e^r: e^r into out, 2^n's bits
    y = min(abs(x[i]) * f(2.0), f(40.0))
    n = np.floor(y * _LOG2E + f(0.5))
    r = (y - n * _LN2_HIGH) - n * _LN2_LOW
    out[i] = f(1.0) + r * (f(1.0) + r * (f(1 / 2) + r * (f(1 / 6) + r * (
        f(1 / 24) + r * (f(1 / 120) + r * (f(1 / 720) + r * f(1 / 5040)))))))
    exponent_bits[i] = (np.int32(n) + np.int32(127)) << np.int32(23)
  power = exponent_bits.view(np.float32)
  for i in range(x.size):
    v = x[i]
    large = f(1.0) - f(2.0) / (out[i] * power[i] + f(1.0))
    s = v * v
    small = v * (f(1.0) + s * (f(-1 / 3) + s * (f(2 / 15) + s * (f(-17 / 315)
                                                                + s * f(62 / 2835)))))
    out[i] = small if abs(v) < _TANH_SERIES_BELOW else np.copysign(large, v)


@numba.njit(**_KERNEL)
def _activate(pre, code):
  out = np.empty_like(pre)
  flat_in, flat_out = pre.ravel(), out.ravel()
  if code == 0:
    tanh_into(flat_in, flat_out, np.empty(flat_in.size, dtype=np.int32))
  elif code == 1:
    for i in range(flat_in.size):
      flat_out[i] = max(flat_in[i], np.float32(0.0))
  else:
    for i in range(flat_in.size):
      a = flat_in[i]
      flat_out[i] = a if a > 0 else np.expm1(a)
  return out


@numba.njit(**_KERNEL)
def _times_derivative(grad, pre, out, code):
  """grad * d out / d pre, in place, as autograd's backward formulas take them."""
  g, a, h = grad.ravel(), pre.ravel(), out.ravel()
  if code == 0:
    for i in range(g.size):
      g[i] *= np.float32(1.0) - h[i] * h[i]
  elif code == 1:
    for i in range(g.size):
      g[i] = g[i] if h[i] > 0 else np.float32(0.0)
  else:
    for i in range(g.size):
      g[i] = g[i] if a[i] > 0 else g[i] * np.exp(a[i])


@numba.njit(**_KERNEL)
def _weights(theta, offset, rows, columns):
  return theta[offset:offset + rows * columns].reshape((rows, columns))


@numba.njit(**_KERNEL)
def _forward(x, theta, sizes, offsets, code):
  """(output, [layer inputs], [hidden pre-activations]) of an MLP whose layer
  k has its (out, in) weights at offsets[2k] and its bias at offsets[2k + 1]."""
  inputs = [x]
  pre = [x]  # pre[k + 1]: layer k's pre-activation (pre[0] is a placeholder)
  h = x
  layers = sizes.size - 1
  for k in range(layers):
    weight = _weights(theta, offsets[2 * k], sizes[k + 1], sizes[k])
    bias = theta[offsets[2 * k + 1]:offsets[2 * k + 1] + sizes[k + 1]]
    a = np.dot(h, weight.T)
    for r in range(a.shape[0]):
      a[r] += bias
    if k == layers - 1:
      return a, inputs, pre
    pre.append(a)
    h = _activate(a, code)
    inputs.append(h)
  return h, inputs, pre  # not reached: an MLP has at least one layer


@numba.njit(**_KERNEL)
def _backward(grad, inputs, pre, theta, sizes, offsets, code, gradient):
  """Writes the weight and bias gradients for ``grad`` on the output into
  ``gradient`` (laid out as ``theta``)."""
  for k in range(sizes.size - 2, -1, -1):
    rows, columns = sizes[k + 1], sizes[k]
    _weights(gradient, offsets[2 * k], rows, columns)[:] = np.dot(grad.T, inputs[k])
    bias = gradient[offsets[2 * k + 1]:offsets[2 * k + 1] + rows]
    bias[:] = 0.0
    for r in range(grad.shape[0]):
      bias += grad[r]
    if k:
      grad = np.dot(grad, _weights(theta, offsets[2 * k], rows, columns))
      _times_derivative(grad, pre[k], inputs[k], code)


# The kernels' arguments, grouped (numba takes named tuples of arrays and scalars).
# Layout: each network's layer widths and the flat offsets of its layers'
# weights and biases (layer k: offsets[2k], offsets[2k + 1]), log sigma's
# offset, and the (actor, critic) activation codes.
Layout = collections.namedtuple(
    "Layout", "actor_sizes actor_offsets critic_sizes critic_offsets log_std_offset activation")
Loss = collections.namedtuple(
    "Loss", "scale_floor clip_low clip_high critic_coeff normalize_advantage")
Adam = collections.namedtuple("Adam", "lr beta1 beta2 eps")
Batch = collections.namedtuple(
    "Batch", "x x_critic preimage jacobian old_log_prob advantage value_target")


@numba.njit(**_KERNEL)
def minibatch_gradient(theta, gradient, rows, batch, layout, loss):
  """(objective, critic loss) of the minibatch ``rows`` of ``batch``, as
  :meth:`AnalyticUpdate.losses_and_gradients`; their gradient into
  ``gradient`` (laid out as ``theta``)."""
  f32 = np.float32
  count = rows.size
  actions = batch.preimage.shape[1]
  adv = np.empty(count, dtype=np.float32)
  mean, spread = 0.0, 1.0
  if loss.normalize_advantage and count > 1:
    mean = batch.advantage[rows].astype(np.float64).mean()
    spread = max(np.sqrt(((batch.advantage[rows] - mean) ** 2).sum() / (count - 1)), _STD_FLOOR)
  for i in range(count):
    adv[i] = f32((batch.advantage[rows[i]] - mean) / spread)
  # the actor: the clipped surrogate and its gradient on loc and log sigma
  loc, inputs, pre = _forward(np.ascontiguousarray(batch.x[rows]), theta, layout.actor_sizes,
                              layout.actor_offsets, layout.activation[0])
  raw_scale = np.exp(theta[layout.log_std_offset:layout.log_std_offset + actions])
  scale = np.maximum(raw_scale, loss.scale_floor)
  variance = scale * scale
  log_normalizer = np.log(scale) + f32(LOG_SQRT_TWO_PI)
  grad_loc = np.empty_like(loc)
  grad_log_std = np.zeros(actions, dtype=np.float32)
  objective = 0.0
  for i in range(count):
    r = rows[i]
    log_weight = batch.jacobian[r] - batch.old_log_prob[r]
    for j in range(actions):
      offset = batch.preimage[r, j] - loc[i, j]
      log_weight += -(offset * offset) / (f32(2.0) * variance[j]) - log_normalizer[j]
    gain = np.exp(log_weight) * adv[i]
    clipped_gain = np.exp(min(max(log_weight, loss.clip_low), loss.clip_high)) * adv[i]
    objective -= min(gain, clipped_gain)
    # d objective / d log_weight; a tie of the min splits it in half
    share = f32(1.0) if gain < clipped_gain else (f32(0.5) if gain == clipped_gain else f32(0.0))
    inside = f32(1.0) if loss.clip_low <= log_weight <= loss.clip_high else f32(0.0)
    grad_log_weight = -(share * gain + (f32(1.0) - share) * clipped_gain * inside) / count
    for j in range(actions):
      offset = batch.preimage[r, j] - loc[i, j]
      grad_loc[i, j] = grad_log_weight * offset / variance[j]
      grad_log_std[j] += grad_log_weight * (offset * offset / variance[j] - f32(1.0))
  for j in range(actions):  # no gradient through the scale's floor
    gradient[layout.log_std_offset + j] = (grad_log_std[j] if raw_scale[j] >= loss.scale_floor
                                           else f32(0.0))
  _backward(grad_loc, inputs, pre, theta, layout.actor_sizes, layout.actor_offsets,
            layout.activation[0], gradient)
  # the critic: critic_coeff * mean squared error
  value, inputs, pre = _forward(np.ascontiguousarray(batch.x_critic[rows]), theta,
                                layout.critic_sizes, layout.critic_offsets, layout.activation[1])
  grad_value = np.empty_like(value)
  critic = 0.0
  for i in range(count):
    error = value[i, 0] - batch.value_target[rows[i]]
    critic += loss.critic_coeff * error * error
    grad_value[i, 0] = f32(2.0 * loss.critic_coeff / count) * error
  _backward(grad_value, inputs, pre, theta, layout.critic_sizes, layout.critic_offsets,
            layout.activation[1], gradient)
  return objective / count, critic / count


@numba.njit(**_KERNEL)
def _epochs(theta, first_moment, second_moment, step, adam, batch, orders, minibatch_size,
            layout, loss, max_grad_norm):
  """All epochs of one update, in place on theta and Adam's moments; returns
  (objective, critic loss) per minibatch step (steps, 2)."""
  f32 = np.float32
  size = batch.x.shape[0]
  history = np.zeros((orders.shape[0] * (size // minibatch_size), 2), dtype=np.float32)
  gradient = np.zeros_like(theta)
  n = 0
  for epoch in range(orders.shape[0]):
    for start in range(0, size - minibatch_size + 1, minibatch_size):
      history[n] = minibatch_gradient(theta, gradient, orders[epoch, start:start + minibatch_size],
                                      batch, layout, loss)
      # clip_grad_norm_: every gradient times max_norm / (norm + 1e-6), at most 1
      factor = f32(min(max_grad_norm / (np.sqrt((gradient.astype(np.float64) ** 2).sum())
                                        + 1e-6), 1.0))
      # Adam, torch's rule: a bias-corrected step size, eps outside the root
      step += 1.0
      step_size = f32(adam.lr / (1.0 - adam.beta1 ** step))
      root_correction2 = f32(np.sqrt(1.0 - adam.beta2 ** step))
      keep1, keep2 = f32(1.0 - adam.beta1), f32(1.0 - adam.beta2)
      for p in range(theta.size):
        g = gradient[p] * factor
        first_moment[p] += (g - first_moment[p]) * keep1
        second_moment[p] = f32(adam.beta2) * second_moment[p] + keep2 * g * g
        theta[p] -= step_size * first_moment[p] / (np.sqrt(second_moment[p]) / root_correction2
                                                   + f32(adam.eps))
      n += 1
  return history


def _layout(layers, start):
  """(sizes, offsets, next offset) of linear layers in a flat vector from ``start``."""
  sizes = [layers[0].in_features] + [layer.out_features for layer in layers]
  offsets, position = [], start
  for layer in layers:
    offsets += [position, position + layer.weight.numel()]
    position += layer.weight.numel() + layer.bias.numel()
  return np.array(sizes, dtype=np.int64), np.array(offsets, dtype=np.int64), position


class CompiledUpdate(AnalyticUpdate):
  """:class:`AnalyticUpdate`'s epochs in one numba call (see the module's doc).

  Args:
    loss_module: a :class:`~agents.training.ppo_loss.LeanClipPPOLoss`, as for
      :class:`AnalyticUpdate` (which checks it).
  """

  def __init__(self, loss_module):
    super().__init__(loss_module)
    actor_layers, critic_layers = self._actor.layers, self._critic.layers
    actor_sizes, actor_offsets, end = _layout(actor_layers, 0)
    critic_sizes, critic_offsets, end = _layout(critic_layers, end)
    self._layout = Layout(actor_sizes, actor_offsets, critic_sizes, critic_offsets, end,
                          np.array([_ACTIVATION_CODES[self._actor.activation],
                                    _ACTIVATION_CODES[self._critic.activation]]))
    # The parameters in the flat vector's order: each layer's weight and bias, log sigma last.
    self._flat = [p for layer in actor_layers + critic_layers
                  for p in (layer.weight, layer.bias)] + [self._log_std]
    self._loss = Loss(np.float32(self._scale_floor), np.float32(loss_module.clip_low),
                      np.float32(loss_module.clip_high), np.float32(loss_module.critic_coeff),
                      bool(loss_module.normalize_advantage))  # (the kernel skips it for one row)

  def _batch(self, x, x_critic, preimage, jacobian, old_log_prob, advantage, value_target):
    return Batch(*(np.ascontiguousarray(t.numpy(), dtype=np.float32)
                   for t in (x, x_critic, preimage, jacobian.reshape(-1),
                             old_log_prob.reshape(-1), advantage.reshape(-1),
                             value_target.reshape(-1))))

  def losses_and_gradients(self, x, x_critic, preimage, jacobian, old_log_prob, advantage,
                           value_target):
    """As :meth:`AnalyticUpdate.losses_and_gradients`, computed by the kernel
    that :meth:`run` calls for every minibatch."""
    theta = _flatten(self._flat)
    gradient = np.zeros_like(theta)
    batch = self._batch(x, x_critic, preimage, jacobian, old_log_prob, advantage, value_target)
    objective, critic = minibatch_gradient(theta, gradient, np.arange(x.shape[0]), batch,
                                           self._layout, self._loss)
    gradients = {id(p): piece.clone()
                 for p, piece in zip(self._flat, _pieces(gradient, self._flat))}
    return torch.tensor(objective), torch.tensor(critic), gradients

  def run(self, optimizer, data, epochs, minibatch_size, max_grad_norm):
    """As :meth:`AnalyticUpdate.run`: the epochs of one update on ``data``
    with Adam (the optimiser's state and weights are updated as its own
    steps would); returns [[objective, critic, entropy (0)]] per minibatch."""
    group = _adam_group(optimizer)
    with torch.no_grad():
      batch = self._batch(*self.columns(data))
      size = batch.x.shape[0]
      minibatch_size = min(minibatch_size, size)
      # the sampler's draws: one permutation per epoch, then its next pass
      orders = np.array([torch.randperm(size).numpy() for _ in range(epochs)],
                        dtype=np.int64).reshape(epochs, size)
      torch.randperm(size)
      states = _adam_states(optimizer, self._flat)
      step = float(states[0]["step"])
      theta = _flatten(self._flat)
      first = _flatten([state["exp_avg"] for state in states])
      second = _flatten([state["exp_avg_sq"] for state in states])
      beta1, beta2 = group["betas"]
      adam = Adam(float(group["lr"]), float(beta1), float(beta2), float(group["eps"]))
      with _BLAS.limit(limits=1, user_api="blas"):
        history = _epochs(theta, first, second, step, adam, batch, orders, minibatch_size,
                          self._layout, self._loss, float(max_grad_norm))
      _unflatten(theta, self._flat)
      _unflatten(first, [state["exp_avg"] for state in states])
      _unflatten(second, [state["exp_avg_sq"] for state in states])
      for state in states:
        state["step"].fill_(step + len(history))
    for parameter in self._parameters:
      parameter.grad = None
    return np.column_stack([history, np.zeros(len(history), np.float32)]).tolist()


def _adam_group(optimizer):
  """The one parameter group of plain Adam (the rule the kernel implements)."""
  if type(optimizer) is not torch.optim.Adam or len(optimizer.param_groups) != 1:
    raise TypeError(f"the compiled update implements Adam with one parameter group, got "
                    f"{type(optimizer).__name__} with {len(optimizer.param_groups)}")
  group, = optimizer.param_groups
  if group["weight_decay"] or group["amsgrad"] or group["maximize"]:
    raise TypeError("the compiled update implements plain Adam (no weight decay, amsgrad "
                    "or maximize)")
  return group


def _adam_states(optimizer, parameters):
  """Adam's per-parameter state, made as its first step makes it where missing."""
  states = [optimizer.state[p] for p in parameters]
  for p, state in zip(parameters, states):
    if "step" not in state:
      state["step"] = torch.zeros((), dtype=torch.float32)
      state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
      state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
  return states


def _flatten(tensors):
  return np.concatenate([t.detach().reshape(-1).numpy() for t in tensors]).astype(np.float32)


def _pieces(flat, tensors):
  """The parts of ``flat`` laid out as ``tensors`` (as :func:`_flatten` lays them), as tensors."""
  position = 0
  for t in tensors:
    yield torch.from_numpy(flat[position:position + t.numel()]).reshape(t.shape)
    position += t.numel()


def _unflatten(flat, tensors):
  for t, piece in zip(tensors, _pieces(flat, tensors)):
    t.copy_(piece)
