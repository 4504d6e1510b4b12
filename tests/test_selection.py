"""Choosing the best snapshot inside a run: the criterion, best.pt, the seeds."""

import csv
import math

import pytest
from omegaconf import OmegaConf

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.evaluation.protocol import summarize
from agents.training.checkpoint import load_checkpoint
from agents.training.config import load_config
from agents.training.loop import train
from agents.training.selection import (REPORTING_SEED, Selection, better, check_selection,
                                       criterion_key, evaluate_snapshot, score, shortfall,
                                       summary_lifts)
from tests.test_ppo import TINY

ROWS = ("static", "close_finger_regrasp")


def _record(lift, recovery):
  return {"lift": lift, "shake_12": lift, "shake_15": lift, "recovery_time": recovery,
          "peak_torques": [1.0, 1.0, 1.0], "peak_velocities": [0.5, 0.5, 0.5],
          "terminated_by": None if lift else "dropped"}


def _summary(static_lifts, regrasp):
  """An evaluation summary from constructed trial records: ``static_lifts`` as
  booleans, ``regrasp`` as (lift, recovery seconds or None) pairs."""
  return {"rows": {"static": summarize([_record(lift, None) for lift in static_lifts]),
                   "close_finger_regrasp": summarize([_record(*trial) for trial in regrasp])}}


def test_the_criterion_is_the_mean_lift_then_the_shorter_recovery():
  strong = _summary([True] * 4, [(True, 0.5)] * 3 + [(False, None)])  # 1.0 and 0.75
  assert score(strong) == pytest.approx((0.875, 0.5))
  weaker = _summary([True] * 3 + [False], [(True, 0.3)] * 3 + [(False, None)])
  slower = _summary([True] * 4, [(True, 0.9)] * 3 + [(False, None)])
  assert better(score(strong), score(weaker))  # more lift wins, however slow
  assert better(score(strong), score(slower)) and not better(score(slower), score(strong))
  assert not better(score(strong), score(strong))  # a tie keeps the earlier snapshot
  none = _summary([True] * 4, [(False, None)] * 4)  # no recovery: counted as 10 s
  assert score(none)[1] == 10.0


def test_best_pt_follows_the_best_evaluation_and_survives_a_resume(tmp_path):
  snapshots = []
  for iteration in (10, 20, 30):
    path = tmp_path / f"snapshot_{iteration}.pt"
    path.write_bytes(bytes([iteration]))
    snapshots.append(path)
  chooser = Selection(tmp_path)
  summaries = [_summary([True, False], [(True, 1.0)]),   # 0.75
               _summary([True, True], [(True, 0.8)]),    # 1.0: the best
               _summary([True, True], [(True, 0.9)])]    # 1.0, slower
  for (iteration, path), summary in zip(zip((10, 20, 30), snapshots), summaries):
    chooser.record(summary, path, iteration, iteration * 100, "final", 1.0)
  assert (tmp_path / "best.pt").read_bytes() == bytes([20])
  with (tmp_path / "selection.csv").open(newline="") as handle:
    table = list(csv.DictReader(handle))
  assert [row["best"] for row in table] == ["1", "1", "0"]
  assert [row["lift_static"] for row in table] == ["0.5000", "1.0000", "1.0000"]
  resumed = Selection(tmp_path)  # a resumed run reads the table and goes on choosing
  assert resumed.best == (1.0, 0.8, 20)
  # Equal lifts whose mean the table rounds (5.6 / 6 read back as 0.9333) tie:
  # the slower one does not win on the rounding (iterations 1900 and 2000 of
  # runs/recipe_cubearm_s0).
  (tmp_path / "rounded").mkdir()

  def spread(lifts, recovery):
    rows = {f"row{k}": {"lift": lift, "recovery_time": None} for k, lift in enumerate(lifts)}
    rows["close_finger_regrasp"] = {"lift": 1.0, "recovery_time": recovery}
    return {"rows": rows}

  fast, slow = spread((1.0, 0.95, 0.8, 0.95, 0.9), 0.69), spread((1.0, 0.95, 0.75, 1.0, 0.9), 0.74)
  rounded = Selection(tmp_path / "rounded")
  rounded.record(fast, snapshots[0], 10, 1000, "final", 1.0)
  assert not math.isclose(score(fast)[0], float(rounded.rows[0]["mean_lift"]), abs_tol=1e-9)
  assert Selection(tmp_path / "rounded").record(slow, snapshots[1], 20, 2000, "final", 1.0)[
      "best"] == "0"
  assert (tmp_path / "rounded" / "best.pt").read_bytes() == bytes([10])
  resumed.forget_after(20)  # iterations after the checkpoint are redone
  assert [int(row["iteration"]) for row in resumed.rows] == [10, 20]


# runs/recipe_s3's selections at iterations 2000 and 2200 (20 trials a part):
# static, 5 N, 8 N, close-finger, shallow, dynamic re-grasp, the four props.
RECIPE_S3 = {2000: (0.95, 1.0, 0.70, 1.0, 1.0, 1.0, 0.95, 0.95, 1.0, 0.95),
             2200: (1.0, 1.0, 0.60, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.95)}
PROPS = ("cylinder", "can", "mustard_bottle", "wood_block")
TABLE_I = ("static", "dynamic_5n", "dynamic_8n", "close_finger_regrasp", "shallow_regrasp",
           "dynamic_regrasp")


def _part_summary(lifts, recovery=0.3):
  rows = {row: {"lift": lift, "recovery_time": recovery} for row, lift in zip(TABLE_I, lifts)}
  props = {prop: {"lift": lift, "recovery_time": None} for prop, lift in zip(PROPS, lifts[6:])}
  return {"rows": rows, "props": props}


def test_the_bar_criterion_weighs_the_rows_below_the_bar():
  # The bar: each row's lift at the paper's less 5 points, each prop's at 85 %.
  assert shortfall({"dynamic_8n": 0.70, "static": 1.0, "can": 0.80}) == pytest.approx(
      (0.78 - 0.05 - 0.70) + (0.85 - 0.80))
  assert shortfall({"dynamic_8n": 0.75, "close_finger_regrasp": 0.95, "can": 0.85}) == 0.0
  at_2000, at_2200 = (_part_summary(RECIPE_S3[k]) for k in (2000, 2200))
  # The mean over the ten parts chose 2200 (0.955 against 0.950), whose 8 N
  # falls 13 points below the bar; the bar chooses 2000 (3 points below).
  def mean_key(summary):
    return criterion_key("mean_lift", summary_lifts(summary), 0.3)

  def bar_key(summary):
    return criterion_key("bar", summary_lifts(summary), 0.3)

  assert better(mean_key(at_2200), mean_key(at_2000))
  assert better(bar_key(at_2000), bar_key(at_2200))
  assert not better(bar_key(at_2200), bar_key(at_2000))
  # As little short: the mean lift, then the recovery decide.
  met = _part_summary((1.0,) * 10)
  assert better(bar_key(met), criterion_key("bar", summary_lifts(_part_summary((0.95,) * 10)), 0.3))
  assert better(bar_key(met), criterion_key("bar", summary_lifts(met), 0.4))
  with pytest.raises(ValueError, match="unknown selection.criterion"):
    criterion_key("best_lift", summary_lifts(met), 0.3)


def test_a_resumed_selection_chooses_by_its_criterion(tmp_path):
  snapshots = []
  for iteration in (2000, 2200):
    path = tmp_path / f"snapshot_{iteration}.pt"
    path.write_bytes(bytes([iteration // 100]))
    snapshots.append(path)
  for criterion, kept in (("mean_lift", 22), ("bar", 20)):
    out = tmp_path / criterion
    out.mkdir()
    Selection(out).record(_part_summary(RECIPE_S3[2000]), snapshots[0], 2000, 8_000_000, "final",
                          1.0, criterion)
    # A resumed run reads the incumbent back from selection.csv.
    row = Selection(out).record(_part_summary(RECIPE_S3[2200]), snapshots[1], 2200, 8_800_000,
                                "final", 1.0, criterion)
    assert row["shortfall"] == "0.1300"
    assert (out / "best.pt").read_bytes() == bytes([kept])


def test_no_reporting_seed_can_select(tmp_path):
  settings = load_config().selection
  check_selection(OmegaConf.merge(settings, {"every": 50}))  # seeds 500-519
  for seed, trials in ((990, 20), (1000, 5), (-1, 5)):
    with pytest.raises(ValueError, match="reporting seeds"):
      check_selection(OmegaConf.merge(settings, {"every": 50, "seed": seed, "trials": trials}))
  with pytest.raises(ValueError, match="reporting seeds"):  # refused before any training
    train(load_config(overrides=TINY + ["selection.every=2", "selection.seed=999",
                                        f"logging.output_dir={tmp_path}"]), progress=False)
  assert not (tmp_path / "progress.csv").exists()


def test_a_run_selects_on_its_checkpoints_with_selection_seeds_only(tmp_path, monkeypatch):
  calls = []

  def fake_evaluate(snapshot, settings, output):
    state = load_checkpoint(snapshot)
    calls.append((state["iteration"], int(settings.seed), int(settings.trials)))
    # The first evaluation lifts most: best.pt keeps it, not the last one.
    lift = [True, True] if state["iteration"] == 2 else [True, False]
    return _summary(lift, [(True, 0.5)])

  monkeypatch.setattr("agents.training.loop.evaluate_snapshot", fake_evaluate)
  summary = train(load_config(overrides=TINY + [
      "curriculum=[]", "collector.total_frames=800", "selection.every=2", "selection.trials=3",
      f"logging.output_dir={tmp_path}"]), progress=False)
  assert [iteration for iteration, _, _ in calls] == [2, 4]
  assert all(seed + trials <= REPORTING_SEED for _, seed, trials in calls)
  assert summary["best_iteration"] == 2
  assert load_checkpoint(tmp_path / "best.pt")["iteration"] == 2
  with (tmp_path / "selection.csv").open(newline="") as handle:
    assert [int(row["iteration"]) for row in csv.DictReader(handle)] == [2, 4]


def test_a_selection_evaluation_runs_the_protocol_on_its_seeds(tmp_path):
  settings = OmegaConf.merge(load_config().selection,
                             {"every": 1, "rows": ["static"], "trials": 1, "workers": 1})
  result = evaluate_snapshot(SHIPPED_CHECKPOINT, settings, tmp_path / "evaluation")
  assert result["seed"] == 500 and list(result["rows"]) == ["static"]
  assert result["task_kwargs"] == {"test": "lift"}  # the lift alone: half the time
  assert result["rows"]["static"]["trials"] == 1
  assert (tmp_path / "evaluation" / "evaluation.json").exists()


def test_a_selection_leaves_the_training_as_it_was(tmp_path, monkeypatch):
  # An evaluation that draws from torch's generator (loading a policy builds
  # networks) must not move the run's minibatches: with collectors restarting
  # where the selections fall, a run that selects trains to the weights of
  # one that does not.
  import torch  # pylint: disable=import-outside-toplevel

  def drawing_evaluate(snapshot, settings, output):
    torch.rand(1000)
    return _summary([True], [(True, 0.5)])

  monkeypatch.setattr("agents.training.loop.evaluate_snapshot", drawing_evaluate)
  common = TINY + ["curriculum=[]", "collector.total_frames=800", "collector.restart_every=2"]
  for name, every in (("a", 2), ("b", 0)):
    train(load_config(overrides=common + [f"selection.every={every}",
                                          f"logging.output_dir={tmp_path / name}"]), progress=False)
  selected, plain = (load_checkpoint(tmp_path / name / "checkpoint.pt") for name in "ab")
  assert (tmp_path / "a" / "best.pt").exists() and not (tmp_path / "b" / "best.pt").exists()
  for key in plain["actor"]:
    torch.testing.assert_close(selected["actor"][key], plain["actor"][key], rtol=0, atol=0)
