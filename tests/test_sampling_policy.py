"""The collection sampler draws exactly the actor's actions, and learns with it."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.weight_update import SharedMemWeightSyncScheme

from agents.training.networks import build_networks
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import GraspEnv, make_grasp_env

KEYS = ("loc", "scale", "action", "action_log_prob")
TASK = {"task": "train", "task_kwargs": {"mount": "floating"}}


def _actor(initial_std=0.6):
  probe = GraspEnv(**TASK)
  actor, _, _ = build_networks(probe.observation_spec["observation"].shape[-1], probe.action_spec,
                               initial_std=initial_std)
  return actor


@pytest.mark.parametrize("batch", [1, 16, 500])
@pytest.mark.parametrize("spread", [0.1, 1.0, 30.0])  # 30: tanh saturates, the clamp acts
def test_sampler_returns_the_actors_draw_bit_for_bit(batch, spread):
  actor = _actor()
  sampler = SamplingPolicy(actor)
  observation = torch.randn(batch, actor.module[0].module[0].loc.shape[0]) * spread
  data = TensorDict({"observation": observation}, batch_size=[batch])
  with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
    torch.manual_seed(7)
    expected = actor(data.clone())
    torch.manual_seed(7)
    drawn = sampler(data.clone())
  for key in KEYS:
    torch.testing.assert_close(drawn[key], expected[key], rtol=0, atol=0)


@pytest.mark.parametrize("mode", [None, ExplorationType.DETERMINISTIC])
def test_outside_random_exploration_the_sampler_is_the_actor(mode):
  actor = _actor()
  sampler = SamplingPolicy(actor)
  data = TensorDict({"observation": torch.randn(3, 17)}, batch_size=[3])
  with torch.no_grad(), set_exploration_type(mode):
    torch.manual_seed(1)
    expected, state = actor(data.clone()), torch.get_rng_state()
    torch.manual_seed(1)
    drawn = sampler(data.clone())
  for key in KEYS:
    torch.testing.assert_close(drawn[key], expected[key], rtol=0, atol=0)
  assert torch.equal(torch.get_rng_state(), state)


def test_collector_batches_are_identical_with_the_sampler():
  actor = _actor()
  batches = []
  for policy in (actor, SamplingPolicy(actor)):
    torch.manual_seed(3)
    collector = Collector(GraspEnv(seed=11, num_envs=4, **TASK), policy, frames_per_batch=200,
                          total_frames=400, auto_register_policy_transforms=False)
    batches.append([batch.select(*KEYS, "observation", ("next", "reward"), ("next", "done"))
                    for batch in collector])
    collector.shutdown()
  for with_actor, with_sampler in zip(*batches):
    torch.testing.assert_close(with_sampler, with_actor, rtol=0, atol=0)


# Long (20 s): TorchRL's multisync collector; the lean collector's batches
# follow the actor's weights as multisync's do, bit for bit across updates
# (tests/test_lean_collector.py).
@pytest.mark.long
def test_worker_samplers_follow_the_actor_weights():
  actor = _actor()
  collector = MultiSyncCollector(
      [make_grasp_env] * 2, SamplingPolicy(actor), num_workers=2, frames_per_batch=80,
      total_frames=240, create_env_kwargs=[dict(TASK, seed=2 * i, num_envs=2) for i in range(2)],
      cat_results="stack", weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
      auto_register_policy_transforms=False)
  try:
    for iteration, batch in enumerate(collector):
      with torch.no_grad():
        expected = actor.module[0](batch.select("observation").clone())
      torch.testing.assert_close(batch["loc"], expected["loc"])
      torch.testing.assert_close(batch["scale"], expected["scale"])
      with torch.no_grad():  # an "update": every weight moves
        for parameter in actor.parameters():
          parameter.add_(0.05 * (iteration + 1))
      collector.update_policy_weights_()
  finally:
    collector.shutdown()
