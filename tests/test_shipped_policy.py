"""Regression: the shipped checkpoint grasps and lifts (deterministic, seeded)."""

import pytest

from agents.policies import SHIPPED_CHECKPOINT, TrainedPolicy
from graspsuite import suite


def test_the_shipped_policy_lifts_the_cube_on_static_in_9_of_10_trials():
  policy = TrainedPolicy(SHIPPED_CHECKPOINT)
  env = suite.load("grasp", "static", seed=0, task_kwargs={"test": "lift"})
  lifted = []
  for seed in range(10):
    env.random_state.seed(10_000 + seed)  # apart from the seeds the tables report
    policy.reset()
    timestep = env.reset()
    while not timestep.last():
      timestep = env.step(policy(timestep.observation))
    lifted.append(bool(env.task.episode_metrics["lift"]))
  assert sum(lifted) >= 9, lifted


def test_the_shipped_checkpoint_is_a_trained_run():
  policy = TrainedPolicy(SHIPPED_CHECKPOINT)
  assert policy.frames >= 1_000_000
  with pytest.raises(FileNotFoundError):
    TrainedPolicy(SHIPPED_CHECKPOINT.with_name("missing.pt"))


def test_the_policy_shipped_before_is_kept_beside_it():
  earlier = SHIPPED_CHECKPOINT.with_name("ppo_grasp_arm_finetune_it310.pt")
  policy = TrainedPolicy(earlier)
  assert (policy.iteration, policy.frames) == (310, 1_240_000)
  assert TrainedPolicy(SHIPPED_CHECKPOINT).frames != policy.frames
