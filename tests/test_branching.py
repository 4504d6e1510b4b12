"""A run branched at another run's stage end trains as the variant from scratch."""

import csv

import pytest
import torch
from omegaconf import OmegaConf

from agents.experiments.recipe import DRAW_SEED_STRIDE, last_stage_draw
from agents.training.branching import branch, first_difference, shared_stages, stage_end_path
from agents.training.checkpoint import load_checkpoint
from agents.training.config import DEFAULT_CONFIG, load_config
from agents.training.loop import train
from tests.test_curriculum import STAGE_ONE, STAGED


def _progress(out):
  with open(out / "progress.csv", newline="") as handle:
    return [{k: v for k, v in row.items() if k not in ("fps", "collect_seconds", "update_seconds")}
            for row in csv.DictReader(handle)]


def test_the_default_recipe_shares_the_stages_a_variant_leaves_alone():
  recipe = load_config()
  assert shared_stages(recipe, load_config(overrides=["env.props=[cube,wood_block]"])) == 2
  assert shared_stages(recipe, load_config(overrides=["collector.total_frames=12000000",
                                                      "selection.trials=40"])) == 3
  assert shared_stages(recipe, load_config(overrides=["seed=1"])) == 0
  assert shared_stages(recipe, load_config(overrides=["ppo.epochs=5"])) == 0
  assert shared_stages(recipe, load_config(overrides=["network.critic_hidden=[128,128]"])) == 0
  assert shared_stages(recipe, recipe) == 3  # never the last: something is left to train
  # A run written before network.critic_hidden, collector.seed or
  # ppo.lr_final existed: their nulls are the fields left out.
  older = load_config()
  del older.network.critic_hidden
  del older.collector.seed
  del older.ppo.lr_final
  for stage in older.curriculum:
    del stage.ppo.lr_final
  assert shared_stages(older, recipe) == 3 and first_difference(older, recipe) is None
  # The stages before the last write out a constant step size: an anneal
  # set at the top anneals the last stage alone.
  assert shared_stages(recipe, load_config(overrides=["ppo.lr_final=1e-5"])) == 3
  # The final stage alone with early pushes: the others write out the paper's 0.
  final_only = load_config(overrides=["env.task_kwargs.train_push_at_start=0.5"])
  assert shared_stages(recipe, final_only) == 3
  assert shared_stages(recipe, load_config(overrides=[
      "env.task_kwargs.train_push_at_start=0.5",
      "curriculum.2.task_kwargs.train_push_at_start=0.5"])) == 2  # the arm stage pushes early too
  # A stage that does not set a field takes the config's: a top-level change reaches it.
  assert shared_stages(recipe, load_config(overrides=["env.task_kwargs.contact_count=points"])) == 0
  assert shared_stages(recipe, load_config(overrides=["env.task_kwargs.beta=0.5"])) == 3
  # A reward weight the stages do not set reaches them all, unless each
  # writes out the paper's value, which counts as leaving it out.
  collision = "task_kwargs.reward_weights.collision"
  assert shared_stages(recipe, load_config(overrides=[f"env.{collision}=-5"])) == 0
  assert shared_stages(recipe, load_config(overrides=[f"env.{collision}=-5"] + [
      f"curriculum.{k}.{collision}=-1.0" for k in range(3)])) == 3


def test_a_branched_run_repeats_the_variant_trained_from_scratch(tmp_path):
  # The base: stage one (obj_vel -2, 400 frames), then the config's weights;
  # the variant changes only the last stage's p_objVel.
  base, branched, scratch = tmp_path / "base", tmp_path / "branched", tmp_path / "scratch"
  common = STAGED + [STAGE_ONE, "selection.every=0"]
  variant = common + ["env.task_kwargs.reward_weights.obj_vel=-5.0"]
  base_config = load_config(overrides=common + [f"logging.output_dir={base}"])
  train(base_config, progress=False)
  kept = load_checkpoint(stage_end_path(base, 0, "stage 0"))
  assert (kept["iteration"], kept["frames"]) == (2, 400)
  (base / "config.yaml").write_text(OmegaConf.to_yaml(base_config))
  config = load_config(overrides=variant + [f"logging.output_dir={branched}"])
  info = branch(base, config)
  assert (info["stage"], info["iteration"], info["frames"]) == ("stage 0", 2, 400)
  assert info["prefix_seconds"] > 0
  train(config, resume=True, progress=False)
  train(load_config(overrides=variant + [f"logging.output_dir={scratch}"]), progress=False)
  one, two = (load_checkpoint(path / "checkpoint.pt") for path in (branched, scratch))
  assert one["iteration"] == two["iteration"] == 4
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], two["actor"][key], rtol=0, atol=0, msg=key)
  assert _progress(branched) == _progress(scratch)
  base_rows = _progress(base)
  assert _progress(branched)[:2] == base_rows[:2] and _progress(branched)[2:] != base_rows[2:]
  with pytest.raises(FileExistsError):  # only into a new folder
    branch(base, config)
  stage_end_path(base, 0, "stage 0").unlink()
  with pytest.raises(FileNotFoundError, match="kept none"):
    branch(base, load_config(overrides=variant + [f"logging.output_dir={tmp_path / 'new'}"]))


def test_a_run_resumed_at_a_stage_end_keeps_that_end(tmp_path):
  # Trained to 400 frames (stage one's end, then its last), then resumed to
  # 800: the resumed run keeps stage one's end as the unbroken run does.
  common = STAGED + [STAGE_ONE, "selection.every=0"]
  whole, two = tmp_path / "whole", tmp_path / "two"
  train(load_config(overrides=common + [f"logging.output_dir={whole}"]), progress=False)
  train(load_config(overrides=common + ["collector.total_frames=400",
                                        f"logging.output_dir={two}"]), progress=False)
  assert not stage_end_path(two, 0, "stage 0").exists()  # the last stage of that run
  train(load_config(overrides=common + [f"logging.output_dir={two}"]), resume=True,
        progress=False)
  one, other = (load_checkpoint(stage_end_path(path, 0, "stage 0")) for path in (whole, two))
  assert one["frames"] == other["frames"] == 400
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], other["actor"][key], rtol=0, atol=0, msg=key)


def test_a_branch_starts_at_the_latest_shared_end_the_base_kept(tmp_path):
  # Two stages before the last (400 and 600 frames); the base lost the
  # second's end, so a variant of the last stage starts at the first's.
  two_stages = ("curriculum=[{until_frames: 400, task_kwargs: {reward_weights: {obj_vel: -2.0}}}, "
                "{until_frames: 600, task_kwargs: {reward_weights: {obj_vel: -3.0}}}]")
  common = STAGED + [two_stages, "selection.every=0"]
  variant = common + ["env.task_kwargs.reward_weights.obj_vel=-5.0"]
  base, branched, scratch = tmp_path / "base", tmp_path / "branched", tmp_path / "scratch"
  base_config = load_config(overrides=common + [f"logging.output_dir={base}"])
  train(base_config, progress=False)
  (base / "config.yaml").write_text(OmegaConf.to_yaml(base_config))
  stage_end_path(base, 1, "stage 1").unlink()
  config = load_config(overrides=variant + [f"logging.output_dir={branched}"])
  assert shared_stages(base_config, config) == 2
  info = branch(base, config)
  assert (info["stage"], info["iteration"]) == ("stage 0", 2)
  assert not stage_end_path(branched, 1, "stage 1").exists()
  train(config, resume=True, progress=False)
  train(load_config(overrides=variant + [f"logging.output_dir={scratch}"]), progress=False)
  one, two = (load_checkpoint(path / "checkpoint.pt") for path in (branched, scratch))
  for key in one["actor"]:
    torch.testing.assert_close(one["actor"][key], two["actor"][key], rtol=0, atol=0, msg=key)
  assert _progress(branched) == _progress(scratch)


def test_the_row_starts_variant_branches_from_the_recipe_at_the_arm_end():
  # ppo_grasp_rowstarts.yaml changes only the last stage: its seeds start
  # from a recipe run's arm end, with half the training pushes at t = 0 and
  # beta 0.6.
  from agents.training.config import DEFAULT_CONFIG  # pylint: disable=import-outside-toplevel
  from agents.training.curriculum import stages  # pylint: disable=import-outside-toplevel
  recipe = load_config(DEFAULT_CONFIG)
  variant = load_config(DEFAULT_CONFIG.with_name("ppo_grasp_rowstarts.yaml"))
  assert shared_stages(recipe, variant) == 3
  starts = [(float(s.config.env.task_kwargs.train_push_at_start),
             float(s.config.env.task_kwargs.beta)) for s in stages(variant)]
  assert starts == [(0.0, 0.8), (0.0, 0.8), (0.0, 0.8), (0.5, 0.6)]
  variant.env.task_kwargs.train_push_at_start = 0.0
  variant.env.task_kwargs.beta = 0.8
  assert {key for key in recipe if variant[key] != recipe[key]} == {"logging"}


def test_a_draw_of_the_last_stage_shares_the_stages_before_and_collects_anew(tmp_path):
  # Draw 0 is the run itself; draw 1 seeds the last stage's collectors
  # otherwise: the same first stage (branched there), other episodes after.
  common = STAGED + [STAGE_ONE, "selection.every=0", "seed=3"]
  assert last_stage_draw(DEFAULT_CONFIG, common, 3, 0) == []
  draw = last_stage_draw(DEFAULT_CONFIG, common, 3, 1)
  assert draw == [f"collector.seed={3 + DRAW_SEED_STRIDE}", "curriculum.0.collector.seed=null"]
  with pytest.raises(ValueError, match="0 or more"):
    last_stage_draw(DEFAULT_CONFIG, common, 3, -1)
  base, drawn, same = tmp_path / "base", tmp_path / "drawn", tmp_path / "same"
  base_config = load_config(overrides=common + [f"logging.output_dir={base}"])
  train(base_config, progress=False)
  (base / "config.yaml").write_text(OmegaConf.to_yaml(base_config))
  config = load_config(overrides=common + draw + [f"logging.output_dir={drawn}"])
  assert shared_stages(base_config, config) == 1
  assert branch(base, config)["stage"] == "stage 0"
  train(config, resume=True, progress=False)
  base_rows, drawn_rows = _progress(base), _progress(drawn)
  assert len(drawn_rows) == len(base_rows) == 4
  assert drawn_rows[:2] == base_rows[:2]  # the shared stage
  assert all(a["loss_critic"] != b["loss_critic"]  # every later batch another draw
             for a, b in zip(drawn_rows[2:], base_rows[2:]))
  # The run's own seed written out as the stage's is the run itself, bit for bit.
  train(load_config(overrides=common + ["collector.seed=3", f"logging.output_dir={same}"]),
        progress=False)
  assert _progress(same) == base_rows
