"""The ablation's variants: one removal each, at the same scaled budget; Table II from trials."""

import csv

import pytest

from agents.experiments import ablation
from agents.training.config import DEFAULT_CONFIG, load_config
from agents.training.curriculum import stages, task_kwargs_of


def _stages(variant, frames=3_000_000):
  config = load_config(DEFAULT_CONFIG)
  return stages(load_config(DEFAULT_CONFIG, ablation.variant_overrides(variant, frames, config)))


def test_every_variant_is_the_recipe_scaled_to_the_budget_with_one_removal():
  full = _stages("full")
  # The recipe's 0.48 / 4.8 / 7.0 / 9.4 M frames scaled to 3 M, in whole batches.
  assert [stage.end for stage in full] == [152000, 1532000, 2236000, 3000000]
  assert [task_kwargs_of(s)["mount"] for s in full] == ["floating"] * 2 + ["arm"] * 2
  assert [s.config.selection.every for s in full] == [0, 0, 0, 100]
  no_speed = _stages("no_obj_vel")  # every stage sets p_objVel: every stage loses it
  assert [task_kwargs_of(s)["reward_weights"]["obj_vel"] for s in no_speed] == [0.0] * 4
  no_topology = _stages("no_topology")
  assert all(task_kwargs_of(s)["reward_weights"]["topology"] == 0.0 for s in no_topology)
  assert [task_kwargs_of(s)["reward_weights"]["obj_vel"] for s in no_topology] == [
      -2.0, -10.0, -10.0, -60.0]  # the rest is the recipe's
  assert all(task_kwargs_of(s)["beta"] == 1.0 for s in _stages("no_initial_states"))
  assert all("beta" not in task_kwargs_of(s) or task_kwargs_of(s)["beta"] != 1.0 for s in full)
  with pytest.raises(ValueError, match="unknown variant"):
    ablation.variant_overrides("no_arm", 3_000_000, load_config(DEFAULT_CONFIG))


def _trial(row, reach, grasped, lift, recovery=None):
  behaviour = {name: 0.0 for name in ablation.MEASURES}
  behaviour.update(min_palm_distance=reach, grasped=grasped)
  return {"row": row, "prop": None, "lift": lift, "recovery_time": recovery,
          "behaviour": behaviour}


def test_table_ii_marks_each_variants_mean_rates_beside_the_papers(tmp_path):
  good = [_trial("static", 0.05, True, True)] * 2 + [_trial("shallow_regrasp", 0.05, True, True,
                                                             0.5)]
  reach_only = [_trial("static", 0.05, False, False)] * 2 + [
      _trial("shallow_regrasp", 0.05, False, False)]
  results = {"full": {0: good, 1: good}, "no_contact": {0: reach_only, 1: good}}
  output = ablation.write_outputs(results, tmp_path)
  markdown = (output / "table2.md").read_text()
  assert "| full | 100 % ✓ | 100 % ✓ | 100 % ✓ | 100 % ✓ | ✓ ✓ ✓ ✓ |" in markdown
  assert "| no_contact | 100 % ✓ | 50 % ✓ | 50 % ✓ | 50 % ✓ | ✓ ✗ ✗ ✗ |" in markdown
  with (output / "table2.csv").open(newline="") as handle:
    rows = list(csv.DictReader(handle))
  assert [(r["variant"], r["seed"]) for r in rows] == [
      ("full", "0"), ("full", "1"), ("full", "mean"), ("no_contact", "0"), ("no_contact", "1"),
      ("no_contact", "mean")]
  assert rows[3]["grasp"] == "0.0000" and rows[3]["paper_grasp"] == "0"
