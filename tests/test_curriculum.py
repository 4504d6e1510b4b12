"""Curriculum stages: task kwargs by frame count, checked and trained."""

import csv

import numpy as np
import pytest
import torch

from agents.training.checkpoint import load_checkpoint
from agents.training.config import load_config
from agents.training.curriculum import stages
from agents.training.loop import train
from graspsuite.tasks.rewards import RewardWeights, TERM_NAMES
from tests.test_ppo import TINY

# 400-step episodes, one environment, 200-frame batches: an episode ends
# every second iteration; the first stage holds the first episode.
STAGED = TINY + ["env.task_kwargs.lift_probability=0.0", "collector.total_frames=800",
                 "curriculum=[]"]
STAGE_ONE = ("curriculum=[{until_frames: 400, task_kwargs: {reward_weights: {obj_vel: -2.0}}}]")


def test_stages_merge_each_stage_onto_the_task_kwargs():
  config = load_config(overrides=["collector.total_frames=960000"])
  (end_one, one), (end_two, two) = stages(config)
  assert (end_one, end_two) == (480000, 960000)
  assert one["reward_weights"] == {"obj_vel": -2.0} and two["reward_weights"] == {"obj_vel": -10.0}
  for kwargs in (one, two):  # the stage changes its key only
    assert kwargs["mount"] == "floating" and kwargs["lift_probability"] == 1.0
  # A stage past the run's end is cut there; no curriculum: one stage.
  assert [end for end, _ in stages(load_config())] == [480000, 20000000]
  short = load_config(overrides=["collector.total_frames=1000"])
  assert [end for end, _ in stages(short)] == [1000]
  assert [end for end, _ in stages(load_config(overrides=["curriculum=[]"]))] == [20000000]


def test_the_command_line_reaches_into_a_stage():
  config = load_config(overrides=["curriculum.0.until_frames=240000",
                        "curriculum.0.task_kwargs.reward_weights.contact=1.0"])
  (end, kwargs), _ = stages(config)
  assert end == 240000 and kwargs["reward_weights"] == {"obj_vel": -2.0, "contact": 1.0}


@pytest.mark.parametrize("curriculum, match", [
    ("[{task_kwargs: {beta: 0.5}}]", "until_frames"),
    ("[{until_frames: 100, kwargs: {}}]", "unknown keys \\['kwargs'\\]"),
    ("[{until_frames: 200}, {until_frames: 100}]", "above 200"),
    ("[{until_frames: 0}]", "above 0"),
    ("[{until_frames: 1.5}]", "integer"),
    ("[3]", "mapping"),
])
def test_malformed_curricula_say_what_is_wrong(curriculum, match):
  with pytest.raises(ValueError, match=match):
    stages(load_config(overrides=[f"curriculum={curriculum}"]))


def test_a_bad_stage_task_kwarg_is_refused_before_training(tmp_path):
  config = load_config(overrides=STAGED + [f"logging.output_dir={tmp_path}",
                                           "curriculum=[{until_frames: 400, task_kwargs: {bta: 1}}]"])
  with pytest.raises(ValueError, match="bta"):
    train(config, progress=False)
  assert not (tmp_path / "progress.csv").exists()


def _rows(out):
  with open(out / "progress.csv", newline="") as handle:
    return [row for row in csv.DictReader(handle) if int(row["episodes"])]


def test_each_stage_trains_with_its_own_reward_weights(tmp_path):
  train(load_config(overrides=STAGED + [STAGE_ONE, f"logging.output_dir={tmp_path}"]),
        progress=False)
  rows = _rows(tmp_path)
  assert [int(row["frames"]) for row in rows] == [400, 800]
  for row, obj_vel in zip(rows, (-2.0, -10.0)):
    terms = np.array([float(row[f"term_{name}"]) for name in TERM_NAMES])
    weights = RewardWeights.from_mapping({"obj_vel": obj_vel}).as_array()
    np.testing.assert_allclose(float(row["episode_return"]), weights @ terms, rtol=1e-4)
    assert float(row["term_obj_vel"]) > 0.01  # the weights differ in what they did


def test_a_staged_run_is_its_stages_trained_with_resume(tmp_path):
  staged, two_commands = tmp_path / "staged", tmp_path / "two"
  train(load_config(overrides=STAGED + [STAGE_ONE, f"logging.output_dir={staged}"]),
        progress=False)
  train(load_config(overrides=STAGED + ["collector.total_frames=400",
                                        "env.task_kwargs.reward_weights.obj_vel=-2.0",
                                        f"logging.output_dir={two_commands}"]), progress=False)
  train(load_config(overrides=STAGED + [f"logging.output_dir={two_commands}"]), resume=True,
        progress=False)
  one, two = (load_checkpoint(path / "checkpoint.pt") for path in (staged, two_commands))
  assert one["frames"] == two["frames"] == 800
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], two["actor"][key], rtol=0, atol=0, msg=key)
  assert [r["episode_return"] for r in _rows(staged)] == [r["episode_return"]
                                                          for r in _rows(two_commands)]
