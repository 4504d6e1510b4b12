"""The analytic update: ClipPPOLoss's losses and gradients without autograd."""

import copy

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import ClipPPOLoss

from agents.analytic_update import AnalyticUpdate
from agents.checkpoint import load_checkpoint
from agents.config import load_config
from agents.networks import build_networks
from agents.observation_scales import physical_statistics
from agents.ppo import _lean_update, train
from agents.ppo_loss import LeanClipPPOLoss
from agents.torchrl_env import make_grasp_env
from tests.test_ppo import TINY

SIZE = 500


def _networks(hidden=(64, 64), activation="tanh", seed=0):
  env = make_grasp_env("static", task_kwargs={"mount": "floating"})
  torch.manual_seed(seed)
  actor, critic, normalizer = build_networks(17, env.action_spec, hidden=hidden,
                                             activation=activation, initial_std=0.6)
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


def _inputs(update, data, lagged=False):
  """The arguments of ``update.losses_and_gradients`` for the whole batch;
  ``lagged``: with sample weights, as the decoupled objective weights them."""
  with torch.no_grad():
    x, x_critic = update.normalized(data["observation"])
    preimage, jacobian = update.preimage(data["action"])
    columns = [x, x_critic, preimage, jacobian, data["action_log_prob"], data["advantage"],
               data["value_target"]]
    if lagged:
      columns.append((update.log_prob(x, preimage, jacobian) - data["action_log_prob"]).exp()
                     .unsqueeze(-1))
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


def test_a_whole_update_gives_the_lean_updates_weights():
  actor, critic = _networks()
  data = _batch(actor)
  with torch.no_grad():
    data["action_log_prob"] = data["action_log_prob"] + 0.0
  weights = {}
  for kind in ("lean", "analytic"):
    actor_k, critic_k = copy.deepcopy(actor), copy.deepcopy(critic)
    loss = _loss(actor_k, critic_k)
    optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
    torch.manual_seed(3)
    if kind == "lean":
      history = _lean_update(loss, optimizer, data.clone(), 2, 100, 0.5)
    else:
      history = AnalyticUpdate(loss).run(optimizer, data.clone(), 2, 100, 0.5)
    weights[kind] = ([p.detach().clone() for p in loss.parameters()], history,
                     torch.get_rng_state())
  (lean, lean_history, lean_rng), (analytic, history, rng) = weights["lean"], weights["analytic"]
  assert torch.equal(lean_rng, rng)  # the same minibatch draws
  assert len(history) == len(lean_history) == 10
  torch.testing.assert_close(torch.tensor(history), torch.tensor(lean_history), rtol=1e-4,
                             atol=1e-5)
  moved = max((a - b).abs().max().item() for a, b in zip(lean, actor.parameters()))
  assert moved > 1e-4
  for want, got in zip(lean, analytic):
    torch.testing.assert_close(got, want, rtol=1e-4, atol=1e-6)


def test_an_entropy_bonus_and_compiling_are_refused(tmp_path):
  actor, critic = _networks()
  with pytest.raises(ValueError, match="no entropy bonus"):
    AnalyticUpdate(LeanClipPPOLoss(actor, critic, entropy_coeff=0.01))
  with pytest.raises(ValueError, match="needs ppo.loss=lean"):
    train(load_config(overrides=TINY + ["ppo.loss=analytic", "ppo.compile=true",
                                        f"logging.output_dir={tmp_path}"]), progress=False)


def test_a_run_trains_with_it_close_to_the_lean_updates_run(tmp_path):
  weights = {}
  for kind in ("lean", "analytic"):
    out = tmp_path / kind
    train(load_config(overrides=TINY + [f"ppo.loss={kind}", "collector.total_frames=400",
                                        f"logging.output_dir={out}"]),
          progress=False)
    weights[kind] = load_checkpoint(out / "checkpoint.pt")["actor"]
  for key, want in weights["lean"].items():
    torch.testing.assert_close(weights["analytic"][key], want, rtol=1e-3, atol=1e-4, msg=key)


def test_the_decoupled_objective_clips_around_the_current_policy_and_weights_by_the_lag():
  # The batch's actor moved after drawing it (as with collector.overlap): the
  # decoupled gradients are autograd's of -mean(min(w r A, w clip(r) A)) with
  # r = pi / pi_now and w = pi_now / pi_drawn (advantages not normalised, so
  # that LeanClipPPOLoss with old log-prob pi_now and advantages w A is that
  # objective).
  actor, critic = _networks()
  data = _batch(actor)
  loss = _loss(actor, critic, normalize=False)
  update = AnalyticUpdate(loss)
  with torch.no_grad():
    x, x_critic = update.normalized(data["observation"])
    preimage, jacobian = update.preimage(data["action"])
    proximal = update.log_prob(x, preimage, jacobian)
    lag = (proximal - data["action_log_prob"]).exp().unsqueeze(-1)
  assert (lag - 1).abs().max() > 0.2  # the lag is not negligible here
  parameters = list(loss.parameters())
  with torch.no_grad():  # move the actor on, so that r != 1 within the update
    for parameter in actor.parameters():
      parameter.add_(0.03 * torch.randn_like(parameter))
  expected = loss(data["observation"], data["action"], proximal, lag * data["advantage"],
                  data["value_target"])
  expected_grads = torch.autograd.grad(sum(expected), parameters)
  with torch.no_grad():
    objective, critic_loss, gradients = update.losses_and_gradients(
        x, x_critic, preimage, jacobian, proximal, data["advantage"], data["value_target"],
        sample_weight=lag)
  torch.testing.assert_close(objective, expected[0].detach(), rtol=1e-5, atol=1e-6)
  for parameter, want in zip(parameters, expected_grads):
    torch.testing.assert_close(gradients[id(parameter)], want, rtol=1e-4, atol=1e-6)


def test_the_decoupled_update_is_the_usual_one_when_the_batch_is_current():
  actor, critic = _networks()
  data = _batch(actor)
  with torch.no_grad():  # the batch's log-probs under the current weights: no lag
    update = AnalyticUpdate(_loss(actor, critic))
    x, _ = update.normalized(data["observation"])
    data["action_log_prob"] = update.log_prob(x, *update.preimage(data["action"]))
  weights = []
  for decoupled in (False, True):
    actor_k, critic_k = copy.deepcopy(actor), copy.deepcopy(critic)
    loss = _loss(actor_k, critic_k)
    optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
    torch.manual_seed(3)
    AnalyticUpdate(loss).run(optimizer, data.clone(), 2, 100, 0.5, decoupled=decoupled)
    weights.append([p.detach().clone() for p in loss.parameters()])
  for want, got in zip(*weights):
    torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-7)


def test_the_decoupled_objective_needs_the_analytic_update(tmp_path):
  with pytest.raises(ValueError, match="needs ppo.loss=compiled or analytic"):
    train(load_config(overrides=TINY + ["ppo.loss=lean", "ppo.decoupled=true",
                                        f"logging.output_dir={tmp_path}"]), progress=False)
