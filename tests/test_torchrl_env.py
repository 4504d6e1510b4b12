"""The TorchRL view of the tasks: specs, and batched equals plain."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from agents.training.torchrl_env import GraspEnv
from graspsuite import suite


@pytest.mark.parametrize("domain, name", suite.ALL_TASKS)
def test_wrapper_passes_check_env_specs(domain, name):
  del domain
  check_env_specs(GraspEnv(name, seed=0), seed=0)


def test_batched_env_passes_check_env_specs():
  check_env_specs(GraspEnv("train", seed=0, num_envs=3), seed=0)


def _actions(steps, envs):
  rng = np.random.default_rng(11)
  low = np.array([-1, -1, -1, -2, -2, -2.0])
  return torch.as_tensor(rng.uniform(low, -low, size=(steps, envs, 6)), dtype=torch.float32)


def test_batched_env_returns_the_transitions_of_separate_envs_with_the_same_seeds():
  steps = 60
  actions = _actions(steps, 2)
  batched = GraspEnv("train", seed=5, num_envs=2, task_kwargs={"mount": "floating"})
  td = batched.reset()
  batched_obs, batched_rewards = [td["observation"].clone()], []
  for t in range(steps):
    td["action"] = actions[t]
    out = batched.step(td)["next"]
    batched_obs.append(out["observation"].clone())
    batched_rewards.append(out["reward"].clone())
    td = batched.reset(out.set("_reset", out["done"])) if out["done"].any() else out
  for i in range(2):
    single = GraspEnv("train", seed=5 + i, task_kwargs={"mount": "floating"})
    td = single.reset()
    np.testing.assert_array_equal(td["observation"], batched_obs[0][i])
    for t in range(steps):
      out = single.step(TensorDict({**td, "action": actions[t, i]}, batch_size=()))["next"]
      np.testing.assert_array_equal(out["reward"], batched_rewards[t][i])
      np.testing.assert_array_equal(out["observation"], batched_obs[t + 1][i])
      td = single.reset() if out["done"].item() else out


def test_reward_terms_and_stable_grasp_ride_along():
  env = GraspEnv("static", seed=0)
  rollout = env.rollout(5)
  assert rollout["next", "reward_terms"].shape == (5, 6)
  assert rollout["next", "stable_grasp"].shape == (5, 1)
  weights = torch.tensor([1, 1, 2, 10, -1, -2.0])
  np.testing.assert_allclose((rollout["next", "reward_terms"] * weights).sum(-1),
                             rollout["next", "reward"].squeeze(-1), rtol=1e-5, atol=1e-5)


def test_an_unstable_episode_is_flagged_and_the_batch_goes_on():
  env = GraspEnv(task="train", seed=0, task_kwargs={"mount": "floating"}, num_envs=2)
  td = env.reset()
  td["action"] = torch.zeros(2, 6)
  env.worlds.environments[1].physics.data.qvel[:] = 1e12
  out = env.step(td)["next"]
  assert out["physics_error"].flatten().tolist() == [0.0, 1.0]
  assert out["terminated"].flatten().tolist() == [False, True]
  assert torch.isfinite(out["observation"][0]).all()


def test_batched_backend_passes_check_env_specs():
  check_env_specs(GraspEnv("train", seed=0, num_envs=3, backend="batched",
                           task_kwargs={"mount": "floating"}), seed=0)


def test_backends_return_the_same_rollout():
  kwargs = {"mount": "floating"}
  torch.manual_seed(0)
  composer = GraspEnv("train", seed=2, num_envs=3, task_kwargs=kwargs).rollout(
      450, break_when_any_done=False)
  torch.manual_seed(0)
  batched = GraspEnv("train", seed=2, num_envs=3, task_kwargs=kwargs, backend="batched").rollout(
      450, break_when_any_done=False)
  assert composer["next", "done"].any()  # the rollout crossed an episode end
  for key in ("observation", "reward", "reward_terms", "stable_grasp", "done", "terminated"):
    np.testing.assert_array_equal(composer["next", key], batched["next", key], err_msg=key)


def test_unknown_backend_is_refused():
  with pytest.raises(ValueError, match="backend"):
    GraspEnv("train", backend="gpu")
