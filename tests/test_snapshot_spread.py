"""agents.experiments.snapshot_spread: every snapshot of a run on fresh trials,
beside selection's reading of it; and evaluations on a chosen list of props."""

import csv
import copy
import json
import pathlib
import shutil

import pytest
import torch

from agents.evaluation.protocol import unseen_props
from agents.experiments import snapshot_spread
from agents.training.checkpoint import (CheckpointError, average_checkpoints, load_checkpoint,
                                       save_checkpoint)

SHIPPED = pathlib.Path(__file__).parents[1] / "agents" / "checkpoints" / "ppo_grasp.pt"


def test_an_evaluation_names_all_four_props_some_or_none():
  assert unseen_props(True) == ("cylinder", "can", "mustard_bottle", "wood_block")
  assert unseen_props(False) == () and unseen_props(None) == ()
  assert unseen_props(["wood_block", "can"]) == ("wood_block", "can")
  assert unseen_props("can") == ("can",)
  with pytest.raises(ValueError, match="'cube'"):
    unseen_props(["can", "cube"])


def test_the_wilson_interval_matches_its_closed_form():
  low, high = snapshot_spread.wilson_interval(72, 100)
  # (0.72 + z²/200 ± z √(0.72·0.28/100 + z²/40000)) / (1 + z²/100), z = 1.96
  assert low == pytest.approx(0.6251, abs=1e-4) and high == pytest.approx(0.7986, abs=1e-4)
  assert snapshot_spread.wilson_interval(0, 20)[0] == 0.0
  assert snapshot_spread.wilson_interval(20, 20)[1] == 1.0
  # Half as many trials, a wider interval around the same rate.
  low20, high20 = snapshot_spread.wilson_interval(14, 20)
  assert high20 - low20 > 2 * (high - low) * 0.9


def test_fresh_trials_keep_clear_of_the_selection_and_reporting_seeds():
  snapshot_spread.check_seeds(2000, 100)
  snapshot_spread.check_seeds(1100, 5)
  for seed, trials in ((500, 20), (1000, 100), (1050, 10), (0, 1)):
    with pytest.raises(ValueError, match="overlap"):
      snapshot_spread.check_seeds(seed, trials)


def test_the_table_joins_each_snapshots_fresh_rate_to_selections_reading(tmp_path):
  (tmp_path / "selection.csv").write_text(
      "iteration,frames,stage,lift_dynamic_8n,lift_wood_block,mean_lift,best\n"
      "1800,7200000,final,0.5500,0.9000,0.7250,0\n1900,7600000,final,0.8500,0.8500,0.8500,1\n")
  readings = snapshot_spread.selection_readings(tmp_path)
  assert readings == {1800: {"dynamic_8n": 0.55, "wood_block": 0.9},
                      1900: {"dynamic_8n": 0.85, "wood_block": 0.85}}
  rows = snapshot_spread.spread_rows({"iteration 1900": (1900, {"dynamic_8n": 0.72}),
                                      "iteration 2000": (2000, {"dynamic_8n": 0.7}),
                                      "stage 02_arm": (None, {"dynamic_8n": 0.61})}, readings, 100)
  assert [(r["checkpoint"], r["iteration"], r["selection_lift"]) for r in rows] == [
      ("iteration 1900", 1900, 0.85), ("iteration 2000", 2000, ""), ("stage 02_arm", "", "")]
  assert rows[0]["low"] == pytest.approx(0.6251, abs=1e-4)
  snapshot_spread.plot_spread(rows, tmp_path / "spread.png")
  assert (tmp_path / "spread.png").stat().st_size > 10_000


def test_a_run_without_snapshots_is_a_clear_error(tmp_path):
  with pytest.raises(ValueError, match="snapshot_every"):
    snapshot_spread.snapshots(tmp_path)


def test_a_mean_of_checkpoints_averages_the_weights_and_keeps_the_normaliser(tmp_path):
  first = load_checkpoint(SHIPPED)
  second = copy.deepcopy(first)
  name = "module.0.module.1.0.weight"
  second["actor"][name] = first["actor"][name] + 1.0
  save_checkpoint(tmp_path / "a.pt", first)
  save_checkpoint(tmp_path / "b.pt", second)
  mean = average_checkpoints([tmp_path / "a.pt", tmp_path / "b.pt"])
  torch.testing.assert_close(mean["actor"][name], first["actor"][name] + 0.5)
  for key in ("module.0.module.0.loc", "module.0.module.0.scale"):
    assert torch.equal(mean["actor"][key], first["actor"][key])
  assert mean["iteration"] == second["iteration"]
  second["actor"]["module.0.module.0.scale"] = first["actor"]["module.0.module.0.scale"] * 2
  save_checkpoint(tmp_path / "b.pt", second)
  with pytest.raises(CheckpointError, match="normalisers differ"):
    average_checkpoints([tmp_path / "a.pt", tmp_path / "b.pt"])


def test_the_command_evaluates_each_checkpoint_once(tmp_path, capsys):
  run = tmp_path / "run"
  (run / "snapshots").mkdir(parents=True)
  (run / "stages").mkdir()
  for path in (run / "snapshots" / "iteration_00100.pt", run / "snapshots" / "iteration_00200.pt",
               run / "stages" / "02_arm.pt"):
    shutil.copy(SHIPPED, path)
  (run / "selection.csv").write_text("iteration,lift_static,mean_lift\n100,0.9500,0.9500\n")
  chosen = snapshot_spread.checkpoints_to_evaluate(run, True, 2, tmp_path)
  assert list(chosen) == ["iteration 100", "iteration 200", "stage 02_arm",
                          "mean of iterations 100-200"]
  assert chosen["mean of iterations 100-200"][1] == tmp_path / "average_100_200.pt"
  with pytest.raises(ValueError, match="1 to 2"):
    snapshot_spread.checkpoints_to_evaluate(run, False, 3, tmp_path)
  (run / "snapshots" / "iteration_00200.pt").unlink()
  argv = [str(run), "--rows", "static", "--props", "--trials", "1", "--seed", "1100",
          "--no-progress"]
  assert snapshot_spread.main(argv) == 0
  with (run / "snapshot_spread" / "spread.csv").open() as f:
    rows = list(csv.DictReader(f))
  assert [(r["checkpoint"], r["cell"], r["selection_lift"]) for r in rows] == [
      ("iteration 100", "static", "0.95")]
  assert rows[0]["lift"] in ("0.0", "1.0")
  # Run again: the written evaluation stands (a marked one is not redone).
  done = run / "snapshot_spread" / "iteration_100.json"
  summary = json.loads(done.read_text())
  summary["lift"] = {"static": 0.5}
  done.write_text(json.dumps(summary))
  assert snapshot_spread.main(argv) == 0
  assert "iteration 100: static 50 %" in capsys.readouterr().out
