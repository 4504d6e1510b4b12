"""The analytic update: ClipPPOLoss's losses and gradients without autograd."""

import copy

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import ClipPPOLoss

from agents.training.analytic_update import AnalyticUpdate
from agents.training.loop import _torchrl_update
from agents.training.networks import build_networks
from agents.training.observation_scales import physical_statistics
from agents.training.ppo_loss import LeanClipPPOLoss
from agents.training.torchrl_env import make_grasp_env

SIZE = 500


def _networks(hidden=(64, 64), activation="tanh", seed=0, critic_hidden=None):
  env = make_grasp_env("static", task_kwargs={"mount": "floating"})
  torch.manual_seed(seed)
  actor, critic, normalizer = build_networks(17, env.action_spec, hidden=hidden,
                                             activation=activation, initial_std=0.6,
                                             critic_hidden=critic_hidden)
  normalizer.set_physical_scales(*physical_statistics())
  return actor, critic


def _batch(actor, seed=0, spread=0.3):
  """A batch drawn by ``actor``, after which the actor moved: ratios != 1, some clipped."""
  torch.manual_seed(seed)
  observation = torch.randn(SIZE, 17) * spread
  observation[:, 10:] = observation[:, 10:].abs() * 50.0  # contact forces, N (log inputs)
  with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
    data = actor(TensorDict({"observation": observation}, [SIZE]))
  data["advantage"] = torch.randn(SIZE, 1)
  data["value_target"] = torch.randn(SIZE, 1)
  with torch.no_grad():
    for parameter in actor.parameters():
      parameter.add_(0.05 * torch.randn_like(parameter))
  return data


def _loss(actor, critic, normalize=True):
  return LeanClipPPOLoss(actor, critic, clip_epsilon=0.2, critic_coeff=0.5,
                         normalize_advantage=normalize)


# (hidden widths, activation) of the networks the gradient tests check
NETWORK_SHAPES = [((64, 64), "tanh"), ((32,), "relu"), ((48, 16), "elu")]


def _inputs(update, data):
  """The arguments of ``update.losses_and_gradients`` for the whole batch."""
  with torch.no_grad():
    x, x_critic = update.normalized(data["observation"])
    preimage, jacobian = update.preimage(data["action"])
    columns = [x, x_critic, preimage, jacobian, data["action_log_prob"], data["advantage"],
               data["value_target"]]
  return columns


def _analytic(loss, data):
  """(objective, critic, gradients in the loss module's parameter order)."""
  update = AnalyticUpdate(loss)
  with torch.no_grad():
    objective, critic, gradients = update.losses_and_gradients(*_inputs(update, data))
  return objective, critic, [gradients[id(p)] for p in loss.parameters()]


@pytest.mark.parametrize("normalize", [True, False])
@pytest.mark.parametrize("hidden, activation", NETWORK_SHAPES)
def test_losses_and_gradients_match_autograd_and_clip_ppo_loss(normalize, hidden, activation):
  actor, critic = _networks(hidden, activation)
  data = _batch(actor)
  loss = _loss(actor, critic, normalize)
  parameters = list(loss.parameters())
  expected = loss(data["observation"], data["action"], data["action_log_prob"],
                  data["advantage"], data["value_target"])
  expected_grads = torch.autograd.grad(sum(expected), parameters)
  reference = ClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_bonus=False, critic_coeff=0.5,
                          loss_critic_type="l2", normalize_advantage=normalize)
  out = reference(data.clone())
  torchrl_grads = torch.autograd.grad(out["loss_objective"] + out["loss_critic"], parameters)
  objective, critic_loss, gradients = _analytic(loss, data)
  assert expected[0].item() != 0.0 and expected[1].item() > 0.0
  for want in (expected[0], out["loss_objective"]):
    torch.testing.assert_close(objective, want.detach(), rtol=1e-5, atol=1e-6)
  for want in (expected[1], out["loss_critic"]):
    torch.testing.assert_close(critic_loss, want.detach(), rtol=1e-5, atol=1e-6)
  for want_grads in (expected_grads, torchrl_grads):
    for parameter, want, got in zip(parameters, want_grads, gradients):
      assert got.shape == parameter.shape
      torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-6)


def test_the_batch_has_clipped_and_unclipped_ratios():
  actor, critic = _networks()
  data = _batch(actor)
  loss = _loss(actor, critic)
  update = AnalyticUpdate(loss)
  with torch.no_grad():
    loc, scale = loss.policy_network(data["observation"])
    from torchrl.modules import TanhNormal  # pylint: disable=import-outside-toplevel
    log_prob = TanhNormal(loc, scale, **loss.distribution_kwargs).log_prob(data["action"])
    preimage, jacobian = update.preimage(data["action"])
  ratio = (log_prob - data["action_log_prob"]).exp()
  assert ((ratio - 1).abs() > 0.2).sum() > 20 and ((ratio - 1).abs() < 0.2).sum() > 20
  # The pre-tanh values and log-Jacobians are the ones TanhNormal.log_prob uses.
  normal = torch.distributions.Normal(loc, scale).log_prob(preimage).sum(-1)
  torch.testing.assert_close(jacobian + normal, log_prob, rtol=1e-5, atol=1e-5)


def test_a_whole_update_gives_clip_ppo_losss_weights():
  # ClipPPOLoss with autograd, minibatches from TorchRL's sampler without
  # replacement (ppo.loss=torchrl's update) against the closed form.
  from torchrl.data import LazyTensorStorage, ReplayBuffer  # pylint: disable=import-outside-toplevel
  from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement  # pylint: disable=import-outside-toplevel
  actor, critic = _networks()
  data = _batch(actor)
  weights = {}
  for kind in ("torchrl", "analytic"):
    actor_k, critic_k = copy.deepcopy(actor), copy.deepcopy(critic)
    torch.manual_seed(3)
    if kind == "torchrl":
      loss = ClipPPOLoss(actor_k, critic_k, clip_epsilon=0.2, entropy_bonus=False,
                         critic_coeff=0.5, loss_critic_type="l2", normalize_advantage=True)
      optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
      buffer = ReplayBuffer(storage=LazyTensorStorage(SIZE), sampler=SamplerWithoutReplacement(),
                            batch_size=100)
      history = _torchrl_update(loss, optimizer, buffer, data.clone(), 2, SIZE // 100, 0.5)
    else:
      loss = _loss(actor_k, critic_k)
      optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
      history = AnalyticUpdate(loss).run(optimizer, data.clone(), 2, 100, 0.5)
    weights[kind] = ([p.detach().clone() for p in (*actor_k.parameters(), *critic_k.parameters())],
                     history, torch.get_rng_state())
  (reference, reference_history, reference_rng) = weights["torchrl"]
  analytic, history, rng = weights["analytic"]
  assert torch.equal(reference_rng, rng)  # the same minibatch draws
  assert len(history) == len(reference_history) == 10
  torch.testing.assert_close(torch.tensor(history), torch.tensor(reference_history), rtol=1e-4,
                             atol=1e-5)
  moved = max((a - b).abs().max().item() for a, b in zip(reference, actor.parameters()))
  assert moved > 1e-4
  for want, got in zip(reference, analytic):
    torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-6)


def test_an_entropy_bonus_is_refused():
  actor, critic = _networks()
  with pytest.raises(ValueError, match="no entropy bonus.*ppo.loss=torchrl"):
    AnalyticUpdate(LeanClipPPOLoss(actor, critic, entropy_coeff=0.01))
