"""Evaluation trials on the batched backend: the composer trials' records, faster."""

import copy
import json

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.evaluation import protocol
from agents.evaluation.batched_trials import BatchedTrials, worlds_for
from agents.evaluation.policies import SHIPPED_CHECKPOINT, make_policy
from agents.training.networks import DeterministicAction
from graspsuite.tasks.grasp_world import ACTION_MAXIMUM, ACTION_MINIMUM

KWARGS = {"mount": "floating", "test": "lift"}


@pytest.fixture(scope="module")
def policy():
  return make_policy("trained", str(SHIPPED_CHECKPOINT))


@pytest.mark.parametrize("gain", [1.0, 30.0])
def test_the_deterministic_action_is_the_actors_bit_for_bit(policy, gain):
  # The shipped actor, and one whose last layer is scaled up so that many
  # actions saturate the tanh at the clamp against the bounds.
  actor = copy.deepcopy(policy.actor)
  with torch.no_grad():
    actor.module[0].module[1][-1].weight.mul_(gain)
  rng = np.random.default_rng(0)
  observations = (rng.normal(size=(300, 17)) * rng.choice([0.1, 3.0, 1e3], size=(300, 1)))
  act = DeterministicAction(actor)
  saturated = 0
  for observation in observations.astype(np.float32):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
      expected = actor(TensorDict({"observation": torch.from_numpy(observation)},
                                  batch_size=()))["action"]
    got = act(torch.from_numpy(observation))
    assert got.dtype == torch.float32
    assert torch.equal(got, expected)
    saturated += int((expected.abs() >= torch.tensor([1.0] * 3 + [2.0] * 3) * 0.9999).any())
  assert (saturated > 100) == (gain > 1.0)


@pytest.mark.parametrize("activation", ["relu", "elu"])
def test_the_deterministic_action_is_the_actors_for_every_activation(activation):
  from torchrl.data import Bounded  # pylint: disable=import-outside-toplevel
  from agents.training.networks import build_networks  # pylint: disable=import-outside-toplevel
  spec = Bounded(low=torch.tensor(ACTION_MINIMUM, dtype=torch.float32),
                 high=torch.tensor(ACTION_MAXIMUM, dtype=torch.float32), shape=(6,))
  torch.manual_seed(3)
  actor, _, _ = build_networks(17, spec, activation=activation)
  act = DeterministicAction(actor)
  observations = torch.from_numpy(np.random.default_rng(1).normal(size=(50, 17)).astype(np.float32))
  with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
    expected = actor(TensorDict({"observation": observations}, batch_size=(50,)))["action"]
  assert torch.equal(act(observations), expected)
  with torch.no_grad():  # weights changed in place are the ones it acts with
    actor.module[0].module[1][0].weight.mul_(2.0)
  with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
    expected = actor(TensorDict({"observation": observations}, batch_size=(50,)))["action"]
  assert torch.equal(act(observations), expected)


def test_worlds_spread_the_trials_over_as_few_rounds_as_can_be():
  assert [worlds_for(n) for n in (1, 5, 16, 17, 20, 32, 33, 100)] == [1, 5, 16, 9, 10, 16, 11, 15]
  with pytest.raises(ValueError, match="at least 1"):
    worlds_for(0)


def test_batched_trials_give_the_composer_trials_records(policy):
  # Four trials of 19-950 steps on two worlds: one world runs seeds 3, 4 and
  # 8 one after the other while the other runs seed 1 (the 8 N push knocks
  # the cube away in three of them), then waits in a padding episode.
  protocol._WORKER.update(policy=policy, task_kwargs=KWARGS, envs={}, batches={})
  seeds = [3, 1, 4, 8]
  expected = [protocol.run_trial("dynamic_8n", seed) for seed in seeds]
  got = BatchedTrials(policy, "dynamic_8n", 2, task_kwargs=KWARGS).run(seeds)
  assert got == expected
  assert [r["seed"] for r in got] == seeds
  assert [r["lift"] for r in got] == [False, True, False, False]
  assert all(r["behaviour"]["min_palm_distance"] > 0.0 for r in got)


def test_evaluate_gives_the_same_tables_on_either_backend(tmp_path):
  tables = {}
  for backend in protocol.BACKENDS:
    protocol.evaluate("trained", str(SHIPPED_CHECKPOINT), trials=2, seed=5, workers=1,
                      rows=("static",), task_kwargs=KWARGS, output=tmp_path / backend,
                      plot=False, progress=False, backend=backend)
    tables[backend] = json.loads((tmp_path / backend / "evaluation.json").read_text())
  assert tables["batched"]["trials"] == tables["composer"]["trials"]
  assert [r["seed"] for r in tables["batched"]["trials"]] == [5, 6]
  assert tables["batched"]["summary"]["rows"] == tables["composer"]["summary"]["rows"]


def test_the_jobs_split_rows_only_to_keep_every_worker_busy():
  one_row = protocol._jobs([("static", None)], 100, 1000, True, 2)
  assert [(job[0], job[1][0], len(job[1])) for job in one_row] == [("static", 1000, 50),
                                                                  ("static", 1050, 50)]
  six_rows = protocol._jobs([(row, None) for row in "abcdef"], 20, 500, True, 2)
  assert [len(job[1]) for job in six_rows] == [20] * 6
  composer = protocol._jobs([("static", "can")], 3, 0, False, 2)
  assert composer == [("static", (s,), "can", False, False) for s in range(3)]


def test_the_scripted_baseline_gives_the_composer_trials_records_batched():
  # One world copy of the scripted grasper a world, its phases reset each
  # trial: seeds 2 and 7 run one after the other on one world while seed 0
  # runs on the other, then the padding.
  protocol._WORKER.update(policy=make_policy("scripted"), task_kwargs=KWARGS, envs={}, batches={})
  seeds = [2, 0, 7]
  expected = [protocol.run_trial("close_finger_regrasp", seed) for seed in seeds]
  scripted = make_policy("scripted")
  got = BatchedTrials(scripted, "close_finger_regrasp", 2, task_kwargs=KWARGS).run(seeds)
  assert got == expected
  assert sum(r["lift"] for r in got) >= 1  # the grasper closes and lifts, not only holds still
  assert scripted.phase == "approach"  # the policy handed in was copied, never stepped


def test_the_batched_backend_is_refused_for_policies_it_cannot_run(tmp_path):
  with pytest.raises(ValueError, match="backend='composer'"):
    protocol.evaluate("random", trials=1, workers=1, output=tmp_path, backend="batched")
  with pytest.raises(ValueError, match="unknown backend"):
    protocol.evaluate("trained", trials=1, workers=1, output=tmp_path, backend="gpu")
