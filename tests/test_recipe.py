"""The recipe over seeds: trained once, resumed, evaluated, and each cell's spread."""

import csv
import json
import time

import pytest

from agents.experiments import recipe
from agents.experiments.seed_statistics import bootstrap_interval, describe, interquartile_mean
from agents.training.config import DEFAULT_CONFIG, load_config
from tests.test_ppo import TINY


def test_the_interquartile_mean_is_the_mean_of_the_middle_half():
  assert interquartile_mean([0.0, 1.0, 2.0, 100.0]) == 1.5  # the middle two of four
  assert interquartile_mean([1.0, 2.0, 3.0, 4.0, 5.0]) == pytest.approx(
      (0.75 * 2 + 3 + 0.75 * 4) / 2.5)  # a quarter of five is not whole: edges weigh 0.75
  assert interquartile_mean([7.0]) == 7.0
  low, high = bootstrap_interval([0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 0.55, 0.65])
  assert 0.5 <= low < interquartile_mean([0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 0.55, 0.65]) < high <= 1.0
  assert bootstrap_interval([0.8] * 4) == (0.8, 0.8)  # seeds that agree leave no spread
  d = describe([0.9, 0.95, 1.0, 0.2])
  assert d["mean"] == pytest.approx(0.7625) and d["iqm"] == pytest.approx(0.925)


def _evaluation(folder, lifts, recovery):
  rows = {row: {"lift": lift, "shake_12": lift, "shake_15": lift,
                "recovery_time": recovery if row.endswith("regrasp") else None}
          for row, lift in lifts.items()}
  folder.mkdir(parents=True)
  (folder / "evaluation.json").write_text(json.dumps(
      {"summary": {"rows": rows, "props": {"can": {"lift": 0.9, "shake_12": 0.9,
                                                   "shake_15": 0.8, "recovery_time": None}}}}))


def test_the_seed_table_and_figure_hold_every_seeds_cells(tmp_path):
  seed_cells = {}
  for seed, lift in ((0, 1.0), (1, 0.8), (2, 0.9)):
    run = tmp_path / f"recipe_s{seed}"
    _evaluation(run / "evaluation", {"static": lift, "dynamic_regrasp": lift - 0.1}, 0.3 + seed)
    seed_cells[seed] = recipe.cells(run)
  assert seed_cells[1][("static", "lift")] == 0.8
  assert seed_cells[2][("dynamic_regrasp", "recovery_time")] == 2.3
  assert ("static", "recovery_time") not in seed_cells[0]
  output = recipe.write_outputs(seed_cells, tmp_path / "summary")
  with (output / "seeds.csv").open(newline="") as handle:
    table = {(row["part"], row["column"]): row for row in csv.DictReader(handle)}
  static = table[("static", "lift")]
  assert [float(static[f"seed_{s}"]) for s in (0, 1, 2)] == [1.0, 0.8, 0.9]
  assert float(static["mean"]) == pytest.approx(0.9) and float(static["paper"]) == 0.97
  assert float(static["iqm_low"]) <= float(static["iqm"]) <= float(static["iqm_high"])
  assert table[("can", "lift")]["paper"] == ""  # the paper gives no numbers for the props
  markdown = (output / "seeds.md").read_text()
  assert "| static Lift | 100 % | 80 % | 90 % | 90 % |" in markdown
  assert (output / "seeds.png").stat().st_size > 10_000


def test_a_seed_is_held_to_the_bar_cell_by_cell(tmp_path):
  run = tmp_path / "recipe_s0"
  # Lifts 0.93 on both rows: static (paper 97 %) is within 5 points, dynamic
  # re-grasp (83 %) above; its recovery 1.2 s is too slow; the can's 0.9 passes.
  _evaluation(run / "evaluation", {"static": 0.93, "dynamic_regrasp": 0.93}, 1.2)
  criteria, (at_paper, total) = recipe.bar(recipe.cells(run), wall_seconds=3000)
  assert criteria == {"lift within 5 points of the paper": (True, []),
                      "recovery under 1 s": (False, ["dynamic_regrasp 1.20 s"]),
                      "objects at 85 %": (True, []), "wall time under 60 min": (True, [])}
  # static 93 / 93 / 93 % against 97 / 90 / 69: two cells; dynamic re-grasp all three.
  assert (at_paper, total) == (5, 6)
  low = recipe.cells(run) | {("static", "lift"): 0.92, ("can", "lift"): 0.84}
  criteria, _ = recipe.bar(low)  # 92 % is the last lift within 5 points of 97 %
  assert criteria["lift within 5 points of the paper"] == (True, [])
  criteria, _ = recipe.bar(low | {("static", "lift"): 0.91}, wall_seconds=4000)
  assert criteria["lift within 5 points of the paper"] == (False, ["static 91 %"])
  assert criteria["objects at 85 %"] == (False, ["can 84 %"])
  assert criteria["wall time under 60 min"] == (False, ["67 min"])
  assert recipe.bar(low)[0]["wall time under 60 min"] == (None, [])
  markdown = recipe.bar_lines({0: low}, {0: None})[2]
  assert markdown.startswith("| 0 | ") and "no: can 84 %" in markdown and "| ? |" in markdown


def test_a_seed_is_trained_once_and_resumed_where_it_stopped(tmp_path, monkeypatch):
  calls = []

  def fake_evaluate(snapshot, settings, output):  # the selection's: no simulation
    calls.append(snapshot)
    rows = {row: {"lift": 1.0, "recovery_time": 0.5} for row in settings.rows}
    return {"rows": rows}

  monkeypatch.setattr("agents.training.loop.evaluate_snapshot", fake_evaluate)
  overrides = TINY + ["curriculum=[]", "selection.every=2", "collector.total_frames=800"]
  args = recipe.parse_args(["--root", str(tmp_path), *overrides])
  stopped = recipe.parse_args(["--root", str(tmp_path), *overrides[:-1],
                               "collector.total_frames=400"])
  recipe.train_seed(3, stopped, progress=False)  # a first stretch, stopped at 400 frames
  run = recipe.train_seed(3, args, progress=False)  # resumed: two more iterations
  assert run == tmp_path / "recipe_s3"
  config = load_config(run / "config.yaml")  # the whole config, seed and folder included
  assert config.seed == 3 and config.logging.output_dir == str(run)
  record = json.loads((run / "recipe.json").read_text())
  assert record["frames"] == 800 and record["train_seconds"] > 0
  with (run / "progress.csv").open(newline="") as handle:
    assert [int(row["iteration"]) for row in csv.DictReader(handle)] == [1, 2, 3, 4]
  evaluated = len(calls)
  before = {name: (run / name).read_bytes() for name in ("recipe.json", "config.yaml")}
  # Finished: nothing trains or selects again, and its record and config stay
  # as written (a logging field new since is not written into them).
  recipe.train_seed(3, recipe.parse_args(["--root", str(tmp_path), *overrides,
                                          "logging.checkpoint_every=2"]), progress=False)
  assert len(calls) == evaluated == 2 and (run / "best.pt").exists()
  assert {name: (run / name).read_bytes() for name in before} == before
  assert json.loads((run / "recipe.json").read_text())["best_iteration"] is not None
  # Another config is not trained on in that run's folder: it needs its own name.
  other = recipe.parse_args(["--root", str(tmp_path), *overrides, "ppo.epochs=1"])
  with pytest.raises(ValueError, match="another config.*--name"):
    recipe.train_seed(3, other, progress=False)
  with pytest.raises(SystemExit):  # a reporting seed below 1000 is refused
    recipe.parse_args(["--eval-seed", "999"])
  # A variant's table goes beside the recipe's, not over it.
  assert recipe.parse_args([]).output == "docs/recipe"
  assert recipe.parse_args(["--name", "armtall"]).output == "docs/recipe_armtall"
  assert recipe.parse_args(["--name", "x", "--output", "elsewhere"]).output == "elsewhere"


def test_a_variant_of_the_later_stages_branches_from_the_recipes_runs(tmp_path, monkeypatch):
  def fake_evaluate(snapshot, settings, output):
    return {"rows": {row: {"lift": 1.0, "recovery_time": 0.5} for row in settings.rows}}

  monkeypatch.setattr("agents.training.loop.evaluate_snapshot", fake_evaluate)
  stage = ("curriculum=[{until_frames: 400, name: early, selection: {every: 0}, "
           "task_kwargs: {reward_weights: {obj_vel: -2.0}}}]")
  common = TINY + [stage, "selection.every=2", "collector.total_frames=800"]
  base = recipe.train_seed(3, recipe.parse_args(["--root", str(tmp_path / "base"), *common]),
                           progress=False)
  variant = recipe.parse_args(["--root", str(tmp_path / "variant"), "--branch-from",
                               str(tmp_path / "base"), *common, "ppo.epochs=1"])
  with pytest.raises(ValueError, match="stage"):  # ppo.epochs reaches the early stage too
    recipe.train_seed(3, variant, progress=False)
  variant = recipe.parse_args(["--root", str(tmp_path), "--name", "later", "--branch-from",
                               str(tmp_path / "base" / "recipe_s{seed}"), *common,
                               "env.task_kwargs.reward_weights.obj_vel=-5.0"])
  run = recipe.train_seed(3, variant, progress=False)
  assert run == tmp_path / "recipe_later_s3"
  branched = json.loads((run / "recipe.json").read_text())["branched_from"]
  assert (branched["base"], branched["stage"], branched["iteration"]) == (str(base), "early", 2)
  assert recipe.wall_seconds(run) == pytest.approx(
      json.loads((run / "recipe.json").read_text())["train_seconds"] + branched["prefix_seconds"])
  with (run / "progress.csv").open(newline="") as handle:
    assert [int(row["iteration"]) for row in csv.DictReader(handle)] == [1, 2, 3, 4]
  assert (run / "best.pt").exists() and (run / "stages" / "00_early.pt").exists()


def test_a_stretchs_wall_time_is_counted_while_it_trains(tmp_path, monkeypatch):
  # recipe.json holds the seconds so far while the run trains (a machine
  # that dies mid-stretch keeps them) and adds the whole stretch at its end.
  run, seen = tmp_path / "run", []

  def slow_train(config, resume, progress):
    time.sleep(0.4)
    seen.append(json.loads((run / "recipe.json").read_text())["train_seconds"])
    return {"frames": 400}

  monkeypatch.setattr("agents.training.loop.train", slow_train)
  monkeypatch.setattr(recipe._Stopwatch, "HEARTBEAT_SECONDS", 0.05)  # pylint: disable=protected-access
  (run).mkdir()
  (run / "recipe.json").write_text(json.dumps({"train_seconds": 100.0}))
  recipe.train_run(run, str(DEFAULT_CONFIG), TINY, progress=False)
  assert 100.2 < seen[0] < 100.4
  record = json.loads((run / "recipe.json").read_text())
  assert 100.4 <= record["train_seconds"] < 101.0 and record["frames"] == 400
