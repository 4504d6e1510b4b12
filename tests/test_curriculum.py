"""Curriculum stages: config fields by frame count, checked, trained and resumed."""

import csv

import numpy as np
import pytest
import torch

from agents.training.checkpoint import load_checkpoint
from agents.training.config import load_config
from agents.training.curriculum import shadowed, stages, task_kwargs_of
from agents.training.loop import train
from graspsuite.entities.floating_mount import WRIST_YAW_RANGE
from graspsuite.tasks.rewards import RewardWeights, TERM_NAMES
from tests.test_ppo import TINY

# 400-step episodes, one environment, 200-frame batches: an episode ends
# every second iteration; the first stage holds the first episode.
STAGED = TINY + ["env.task_kwargs.lift_probability=0.0", "collector.total_frames=800",
                 "curriculum=[]"]
STAGE_ONE = ("curriculum=[{until_frames: 400, task_kwargs: {reward_weights: {obj_vel: -2.0}}}]")


def test_the_default_config_is_the_recipe_in_stages():
  recipe = stages(load_config())
  assert [(stage.name, stage.end) for stage in recipe] == [
      ("contact", 480000), ("floating", 4800000), ("arm", 7000000), ("final", 9400000)]
  assert [task_kwargs_of(stage)["mount"] for stage in recipe] == ["floating"] * 2 + ["arm"] * 2
  assert [task_kwargs_of(stage)["reward_weights"]["obj_vel"] for stage in recipe] == [
      -2.0, -10.0, -10.0, -60.0]
  assert [stage.config.ppo.lr for stage in recipe] == [3.0e-4] * 2 + [1.0e-4] * 2
  assert [stage.config.selection.every for stage in recipe] == [0, 0, 0, 100]
  mix = ["cube"] * 4 + ["cylinder", "can", "mustard_bottle", "wood_block"]
  tall = ["cube"] * 6 + ["mustard_bottle", "wood_block"]
  # The mix and the wrist's yaw stop on the floating mount, the cube and the
  # tall two on the arm; the randomised world in the final stage alone.
  assert [list(stage.config.env.props) for stage in recipe] == [mix, mix, tall, tall]
  assert [task_kwargs_of(stage)["randomization"] is None for stage in recipe] == [
      True, True, True, False]
  assert [task_kwargs_of(stage).get("floating_yaw_range") for stage in recipe] == [
      list(WRIST_YAW_RANGE)] * 2 + [None] * 2
  for stage in recipe:  # a stage changes its own keys only
    assert task_kwargs_of(stage)["lift_probability"] == 1.0
    assert "curriculum" not in stage.config


def test_stages_merge_each_stage_onto_the_config():
  config = load_config(overrides=["collector.total_frames=960000"])
  one, two = stages(config)  # a stage past the run's end is cut there, and the last
  assert (one.end, two.end) == (480000, 960000) and two.name == "floating"
  assert task_kwargs_of(one)["reward_weights"] == {"obj_vel": -2.0}
  short = load_config(overrides=["collector.total_frames=1000"])
  assert [stage.end for stage in stages(short)] == [1000]
  # No curriculum: one stage, the config itself.
  only, = stages(load_config(overrides=["curriculum=[]"]))
  assert only.end == 9400000 and task_kwargs_of(only)["mount"] == "arm"


def test_a_stage_changes_any_config_field():
  config = load_config(overrides=[
      "curriculum=[{until_frames: 1000, name: floating, env: {task_kwargs: {mount: floating}, "
      "props: [cube, can]}, ppo: {lr: 1.0e-3, epochs: 3}, collector: {frames_per_batch: 200}}]",
      "env.task_kwargs.mount=arm", "env.props=null"])
  first, last = stages(config)
  assert (first.name, last.name) == ("floating", "final")
  assert task_kwargs_of(first)["mount"] == "floating" and task_kwargs_of(last)["mount"] == "arm"
  assert list(first.config.env.props) == ["cube", "can"] and last.config.env.props is None
  assert (first.config.ppo.lr, first.config.ppo.epochs) == (1.0e-3, 3)
  assert (last.config.ppo.lr, last.config.ppo.epochs) == (1.0e-4, 10)
  assert first.config.collector.frames_per_batch == 200
  assert first.config.ppo.gamma == last.config.ppo.gamma == 0.99  # the rest is the config's


def test_the_command_line_reaches_into_a_stage():
  config = load_config(overrides=["curriculum.0.until_frames=240000",
                                  "curriculum.0.task_kwargs.reward_weights.contact=1.0"])
  stage = stages(config)[0]
  assert stage.end == 240000
  assert task_kwargs_of(stage)["reward_weights"] == {"obj_vel": -2.0, "contact": 1.0}


def test_an_override_that_a_stage_outvotes_is_named_with_the_overrides_that_reach_it():
  overrides = ["env.props=[cube,can]", "env.task_kwargs.reward_weights.obj_vel=-5",
               "ppo.epochs=3", "env.task_kwargs.prop=can"]
  config = load_config(overrides=overrides)
  props, obj_vel = shadowed(config, overrides)  # the epochs and the prop: no stage sets them
  assert props.startswith("env.props is also set by the curriculum's stages contact, floating,")
  assert props.endswith("curriculum.0.env.props=[cube,can] curriculum.1.env.props=[cube,can]")
  # Every stage weighs p_objVel; the stages' own shorthand is what reaches them.
  assert "stages contact, floating, arm," in obj_vel
  assert obj_vel.endswith(" ".join(f"curriculum.{k}.task_kwargs.reward_weights.obj_vel=-5"
                                   for k in range(3)))
  reached = load_config(overrides=overrides + props.split("add ")[1].split())
  assert [list(stage.config.env.props) for stage in stages(reached)] == [["cube", "can"]] * 4
  assert shadowed(load_config(overrides=["curriculum=[]", "env.props=[can]"]),
                  ["curriculum=[]", "env.props=[can]"]) == []


@pytest.mark.parametrize("curriculum, match", [
    ("[{task_kwargs: {beta: 0.5}}]", "until_frames"),
    ("[{until_frames: 100, kwargs: {}}]", "unknown keys \\['kwargs'\\]"),
    ("[{until_frames: 200}, {until_frames: 100}]", "above 200"),
    ("[{until_frames: 0}]", "above 0"),
    ("[{until_frames: 1.5}]", "integer"),
    ("[3]", "mapping"),
    ("[{until_frames: 100, network: {hidden: [8]}}]", "unknown keys \\['network'\\]"),
    ("[{until_frames: 100, collector: {total_frames: 5}}]", "cannot change"),
    ("[{until_frames: 100, ppo: {lrr: 0.1}}]", "lrr"),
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
  for row, obj_vel in zip(rows, (-2.0, -60.0)):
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


def test_a_stage_switch_carries_the_run_over_with_the_stages_own_fields(tmp_path, monkeypatch):
  # Stage one: the floating mount, 200-frame batches, lr 1e-3, one epoch;
  # then the arm, 400-frame batches, the config's lr 1e-4 and two epochs.
  from agents.training import loop  # pylint: disable=import-outside-toplevel
  seen, made = [], []
  update_call, make = loop._Update.__call__, loop.make_collector  # pylint: disable=protected-access

  def recording_update(self, optimizer, data):
    frames = data.numel()
    losses = update_call(self, optimizer, data)
    seen.append((optimizer.param_groups[0]["lr"], int(self.ppo.epochs), frames,
                 id(optimizer.state[next(iter(optimizer.state))]["exp_avg"])))
    return losses

  def recording_make(config, *args):
    made.append(config.env.task_kwargs.mount)
    return make(config, *args)

  monkeypatch.setattr(loop._Update, "__call__",  # pylint: disable=protected-access
                      recording_update)
  monkeypatch.setattr(loop, "make_collector", recording_make)
  stage = ("curriculum=[{until_frames: 400, env: {task_kwargs: {mount: floating}}, "
           "ppo: {lr: 1.0e-3, epochs: 1}, collector: {frames_per_batch: 200}}]")
  train(load_config(overrides=TINY + [stage, "env.task_kwargs.mount=arm",
                                      "collector.frames_per_batch=400",
                                      "collector.total_frames=1200",
                                      "env.task_kwargs.lift_probability=0.0",
                                      f"logging.output_dir={tmp_path}"]), progress=False)
  assert made == ["floating", "arm"]  # new worlds for the arm
  assert [(lr, epochs, frames) for lr, epochs, frames, _ in seen] == [
      (1.0e-3, 1, 200), (1.0e-3, 1, 200), (1.0e-4, 2, 400), (1.0e-4, 2, 400)]
  assert len({moments for *_, moments in seen}) == 1  # one optimiser state throughout
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  # Adam's steps: 1 epoch x 2 minibatches twice, then 2 epochs x 4 minibatches twice.
  assert state["frames"] == 1200 and state["iteration"] == 4
  steps = {int(s["step"]) for s in state["optimizer"]["state"].values()}
  assert steps == {2 * 2 + 2 * 8} and state["optimizer"]["param_groups"][0]["lr"] == 1.0e-4


def test_a_stage_with_lr_final_anneals_its_step_size_over_its_frames(tmp_path, monkeypatch):
  # Stage one keeps 1e-3; the last, frames 400-1200 in 200-frame batches,
  # goes from the config's 1e-4 to lr_final 0 along a line: each update's
  # step size is the line's at the frames collected so far.
  from agents.training import loop  # pylint: disable=import-outside-toplevel
  seen = []
  update_call = loop._Update.__call__  # pylint: disable=protected-access

  def recording_update(self, optimizer, data):
    seen.append(optimizer.param_groups[0]["lr"])
    return update_call(self, optimizer, data)

  monkeypatch.setattr(loop._Update, "__call__",  # pylint: disable=protected-access
                      recording_update)
  stage = "curriculum=[{until_frames: 400, ppo: {lr: 1.0e-3, lr_final: null}}]"
  train(load_config(overrides=STAGED + [stage, "collector.total_frames=1200", "ppo.lr_final=0.0",
                                        f"logging.output_dir={tmp_path}"]), progress=False)
  np.testing.assert_allclose(seen, [1e-3, 1e-3, 7.5e-5, 5e-5, 2.5e-5, 0.0], rtol=1e-12, atol=0)
  assert loop.step_size(load_config().ppo, 0, 100, 50) == 1e-4  # null: lr throughout
  with pytest.raises(ValueError, match="lr_final must be null or a step size of 0 or more"):
    train(load_config(overrides=STAGED + ["ppo.lr_final=-1e-5",
                                          f"logging.output_dir={tmp_path / 'bad'}"]),
          progress=False)


def _progress(out):
  with open(out / "progress.csv", newline="") as handle:
    return [{k: v for k, v in row.items() if k not in ("fps", "collect_seconds", "update_seconds")}
            for row in csv.DictReader(handle)]


def test_a_run_resumed_inside_a_stage_repeats_the_unstopped_run(tmp_path):
  # Collectors restart every 2 iterations; stopped at iteration 4, inside the
  # second stage, and resumed, the run gives the unstopped run's iterations.
  common = STAGED + [STAGE_ONE, "collector.restart_every=2", "collector.total_frames=1200"]
  whole, stopped = tmp_path / "whole", tmp_path / "stopped"
  train(load_config(overrides=common + [f"logging.output_dir={whole}"]), progress=False)
  train(load_config(overrides=common + ["collector.total_frames=800",
                                        f"logging.output_dir={stopped}"]), progress=False)
  assert load_checkpoint(stopped / "checkpoint.pt")["iteration"] == 4
  train(load_config(overrides=common + [f"logging.output_dir={stopped}"]), resume=True,
        progress=False)
  one, two = (load_checkpoint(path / "checkpoint.pt") for path in (whole, stopped))
  assert one["iteration"] == two["iteration"] == 6
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], two["actor"][key], rtol=0, atol=0, msg=key)
  assert _progress(whole) == _progress(stopped)
  assert sum(int(row["episodes"]) for row in _progress(whole)) >= 2


def test_a_run_stopped_inside_an_annealed_stage_resumes_on_the_same_step_sizes(tmp_path,
                                                                              monkeypatch):
  # Each stage's step size goes from lr to lr_final over its frames. Stopped
  # (as by Ctrl-C) when its third collector starts, at iteration 4 inside
  # the second stage, and resumed with the same config, the run gives the
  # unstopped run's iterations.
  from agents.training import loop  # pylint: disable=import-outside-toplevel
  common = STAGED + [STAGE_ONE, "collector.restart_every=2", "collector.total_frames=1200",
                     "ppo.lr=1e-3", "ppo.lr_final=1e-5"]
  whole, stopped = tmp_path / "whole", tmp_path / "stopped"
  train(load_config(overrides=common + [f"logging.output_dir={whole}"]), progress=False)
  make, calls = loop.make_collector, []

  def stopping_make(*args):
    calls.append(args)
    if len(calls) == 3:
      raise KeyboardInterrupt
    return make(*args)

  monkeypatch.setattr(loop, "make_collector", stopping_make)
  with pytest.raises(KeyboardInterrupt):
    train(load_config(overrides=common + [f"logging.output_dir={stopped}"]), progress=False)
  monkeypatch.setattr(loop, "make_collector", make)
  assert load_checkpoint(stopped / "checkpoint.pt")["iteration"] == 4
  train(load_config(overrides=common + [f"logging.output_dir={stopped}"]), resume=True,
        progress=False)
  one, two = (load_checkpoint(path / "checkpoint.pt") for path in (whole, stopped))
  assert one["iteration"] == two["iteration"] == 6
  assert one["optimizer"]["param_groups"][0]["lr"] == pytest.approx(1e-5, rel=1e-12)
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], two["actor"][key], rtol=0, atol=0, msg=key)
  assert _progress(whole) == _progress(stopped)
