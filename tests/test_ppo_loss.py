"""The lean PPO loss gives ClipPPOLoss's losses and gradients on fixed batches."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.objectives import ClipPPOLoss

from agents.training.agent import build_agent
from agents.training.config import load_config
from agents.training.observation_scales import physical_statistics
from agents.training.ppo_loss import LeanClipPPOLoss
from agents.training.torchrl_env import make_grasp_env


@pytest.fixture(scope="module")
def batch():
  config = load_config()
  env = make_grasp_env("static", task_kwargs={"mount": "floating"})
  torch.manual_seed(0)
  actor, critic, normalizer = build_agent(config, env)
  normalizer.set_physical_scales(*physical_statistics())
  size = 500
  observation = torch.randn(size, 17) * 0.1
  with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
    data = actor(TensorDict({"observation": observation}, [size]))
  data["advantage"] = torch.randn(size, 1)
  data["value_target"] = torch.randn(size, 1)
  with torch.no_grad():  # the policy moved since the batch was drawn: ratios != 1, some clipped
    for parameter in actor.parameters():
      parameter.add_(0.05 * torch.randn_like(parameter))
  return actor, critic, data


@pytest.mark.parametrize("entropy_coeff, normalize", [(0.0, True), (0.0, False), (0.01, True)])
def test_losses_and_gradients_match_clip_ppo_loss(batch, entropy_coeff, normalize):
  actor, critic, data = batch
  reference = ClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_bonus=entropy_coeff > 0,
                          entropy_coeff=entropy_coeff, critic_coeff=0.5, loss_critic_type="l2",
                          normalize_advantage=normalize)
  lean = LeanClipPPOLoss(actor, critic, clip_epsilon=0.2, entropy_coeff=entropy_coeff,
                         critic_coeff=0.5, normalize_advantage=normalize)
  parameters = list(reference.parameters())
  assert {id(p) for p in parameters} == {id(p) for p in lean.parameters()}
  torch.manual_seed(1)  # the entropy estimate draws a sample
  out = reference(data.clone())
  expected = [out["loss_objective"], out["loss_critic"],
              out.get("loss_entropy", torch.zeros(()))]
  expected_grads = torch.autograd.grad(sum(expected), parameters)
  torch.manual_seed(1)
  got = lean(data["observation"], data["action"], data["action_log_prob"], data["advantage"],
             data["value_target"])
  got_grads = torch.autograd.grad(sum(got), parameters)
  assert expected[0].item() != 0.0 and expected[1].item() > 0.0
  for a, b in zip(expected, got):
    torch.testing.assert_close(a, b, rtol=1e-6, atol=1e-7)
  for a, b in zip(expected_grads, got_grads):
    torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-7)
  if entropy_coeff == 0.0:  # the same operations: the same numbers
    for a, b in zip(expected_grads, got_grads):
      assert torch.equal(a, b)


def test_a_non_tanh_normal_actor_is_refused(batch):
  actor, critic, _ = batch
  actor.module[1].distribution_class = torch.distributions.Normal
  try:
    with pytest.raises(TypeError, match="TanhNormal"):
      LeanClipPPOLoss(actor, critic)
  finally:
    from torchrl.modules import TanhNormal  # pylint: disable=import-outside-toplevel
    actor.module[1].distribution_class = TanhNormal
