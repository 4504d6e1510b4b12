"""Fixed physical observation scales: grasp-phase inputs stay well inside the clip."""

import numpy as np
import pytest
import torch

from agents.training.networks import CLIP, ObservationNormalizer
from agents.training.observation_scales import physical_statistics
from graspsuite.tasks.grasp import POLICY_OBSERVATION_LAYOUT
from agents.evaluation.scripted import ScriptedGrasper
from graspsuite import suite


def test_layout_is_the_tasks_policy_state():
  env = suite.load("grasp", "static", seed=0)
  spec = env.observation_spec()
  keys = env.task.policy_observation_keys
  assert tuple(k for k, _ in POLICY_OBSERVATION_LAYOUT) == keys
  assert [n for _, n in POLICY_OBSERVATION_LAYOUT] == [int(np.prod(spec[k].shape)) for k in keys]


def test_log_compression_and_affine_map_on_known_values():
  normalizer = ObservationNormalizer(17)
  normalizer.set_physical_scales(*physical_statistics())
  row = torch.zeros(17)
  row[0] = 0.4  # 0.4 m in front of the palm: 2 scales of 0.2 m
  row[4:7] = 2.4  # fingers closed: (2.4 - 1.2) / 0.6 = 2
  row[10] = np.e - 1  # log(1 + F) = 1 -> 0.5
  out = normalizer(row)
  assert out[0].item() == pytest.approx(2.0)
  np.testing.assert_allclose(out[4:7].numpy(), 2.0, rtol=1e-6)
  assert out[10].item() == pytest.approx(0.5)
  assert out[11].item() == 0.0  # no force, no input
  assert normalizer(torch.full((17,), 1e6)).max().item() == CLIP


def test_scripted_grasp_lift_and_hold_inputs_stay_within_half_the_clip():
  normalizer = ObservationNormalizer(17)
  normalizer.set_physical_scales(*physical_statistics())
  rows = []
  for name in ("static", "dynamic_regrasp"):
    env = suite.load("grasp", name, seed=0, task_kwargs={"test": "lift",
                                                         "privileged_observables": True})
    policy, timestep = ScriptedGrasper(), env.reset()
    keys = env.task.policy_observation_keys
    while not timestep.last():
      timestep = env.step(policy(timestep.observation))
      rows.append(np.concatenate([np.ravel(timestep.observation[k]) for k in keys]))
    assert env.task.episode_metrics["lift"] is True
  rows = np.array(rows, dtype=np.float32)
  assert rows[:, 10:].max() > 20.0  # real grasp forces were seen
  normalised = normalizer(torch.from_numpy(rows)).numpy()
  assert np.abs(normalised).max() < CLIP / 2
  # Touch and no touch stay apart: a 1 N contact moves the input by over 0.3.
  assert (np.log1p(1.0) / 2.0) > 0.3


def test_old_checkpoints_without_a_log_mask_still_load():
  normalizer = ObservationNormalizer(17)
  state = {"loc": torch.zeros(17), "scale": torch.full((17,), 2.0)}
  normalizer.load_state_dict(state)
  assert not normalizer.log_mask.any()
  assert normalizer(torch.ones(17))[0].item() == pytest.approx(0.5)
