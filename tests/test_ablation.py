"""The ablation's variants: one removal each, at the same scaled budget; Table II from trials."""

import csv
import json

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


def _progress(folder, term_values, episodes=None):
  """A progress.csv whose term_contact is ``term_values`` (the other terms 1.0)."""
  from agents.training.log import COLUMNS  # pylint: disable=import-outside-toplevel
  folder.mkdir(parents=True)
  with (folder / "progress.csv").open("w", newline="") as handle:
    writer = csv.DictWriter(handle, fieldnames=COLUMNS)
    writer.writeheader()
    for k, value in enumerate(term_values):
      row = {c: "1.0" for c in COLUMNS if c.startswith("term_")}
      row.update(iteration=k + 1, frames=4000 * (k + 1), term_contact=value,
                 episodes=(episodes or [1] * len(term_values))[k])
      writer.writerow(row)
  return folder


def test_term_curves_average_seeds_and_smooth_over_iterations_with_episodes(tmp_path):
  from agents.experiments import term_curves  # pylint: disable=import-outside-toplevel
  # An iteration without a finished episode carries its last value on.
  run = _progress(tmp_path / "a", [2.0, 4.0, 99.0, 6.0], episodes=[1, 1, 0, 1])
  frames, curves = term_curves.term_curves(run, window=2)
  assert frames.tolist() == [4000, 8000, 12000, 16000]
  assert curves["contact"].tolist() == [2.0, 3.0, 4.0, 5.0]  # means of (2), (2,4), (4,4), (4,6)
  other = _progress(tmp_path / "b", [4.0, 8.0, 8.0])
  frames, curves = term_curves.variant_curves([run, other], window=1)
  assert frames.tolist() == [4000, 8000, 12000]  # cut to the shorter run
  mean, low, high = curves["contact"]
  assert mean.tolist() == [3.0, 6.0, 6.0] and low.tolist() == [2.0, 4.0, 4.0]
  assert high.tolist() == [4.0, 8.0, 8.0]
  png = term_curves.plot_term_curves({"full": [run, other], "no_contact": [run]},
                                     tmp_path / "terms.png", window=2)
  assert png.stat().st_size > 10_000
  with pytest.raises(ValueError, match="no runs"):
    term_curves.plot_term_curves({}, tmp_path / "none.png")


def test_the_command_trains_each_variant_once_and_writes_table_ii(tmp_path, monkeypatch):
  from tests.test_ppo import TINY  # pylint: disable=import-outside-toplevel
  selections = []

  def fake_selection(snapshot, settings, output):  # the run's own choosing: no simulation
    selections.append(snapshot)
    return {"rows": {row: {"lift": 1.0, "recovery_time": 0.5} for row in settings.rows}}

  monkeypatch.setattr("agents.training.loop.evaluate_snapshot", fake_selection)
  root, output = tmp_path / "runs", tmp_path / "table"
  argv = ["--variants", "full", "no_contact", "--seeds", "0", "--frames", "400", "--trials", "1",
          "--workers", "1", "--root", str(root), "--output", str(output), "--no-progress",
          *TINY, "curriculum=[]", "selection.every=2"]
  assert ablation.main(argv) == 0
  runs = {variant: root / f"ablation_{variant}_s0" for variant in ("full", "no_contact")}
  weights = {v: load_config(run / "config.yaml").env.task_kwargs.reward_weights
             for v, run in runs.items()}
  assert weights["no_contact"].contact == 0.0 and "contact" not in weights["full"]
  assert {k: v for k, v in weights["no_contact"].items() if k != "contact"} == weights["full"]
  for run in runs.values():
    with (run / "progress.csv").open(newline="") as handle:
      assert [int(row["iteration"]) for row in csv.DictReader(handle)] == [1, 2]
    trials = json.loads((run / "capabilities" / "evaluation.json").read_text())["trials"]
    assert sorted(t["row"] for t in trials) == sorted(ablation.EVALUATION_ROWS)
  lines = (output / "table2.md").read_text().splitlines()
  assert [line.split(" | ")[0] for line in lines[2:]] == ["| full", "| no_contact"]
  assert lines[3].endswith("| ✓ ✗ ✗ ✗ |") and (output / "terms.png").exists()
  written = {p: p.read_bytes() for run in runs.values()
             for p in (run / "progress.csv", run / "capabilities" / "evaluation.json")}

  def no_evaluation(*args, **kwargs):
    raise AssertionError("a written evaluation is evaluated again")

  # Again: the finished runs are not trained, selected or evaluated again.
  monkeypatch.setattr("agents.evaluation.protocol.evaluate", no_evaluation)
  assert ablation.main(argv) == 0
  assert len(selections) == 2 and {p: p.read_bytes() for p in written} == written
