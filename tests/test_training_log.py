"""The learning-curve figure: drawn from progress.csv with the run's own weights."""

import pytest

from agents.training.checkpoint import save_checkpoint
from agents.training.log import (COLUMNS, TrainingLog, plot_learning_curve, run_weight_stages,
                                 run_weights, weights_of_rows)


def _write_run(tmp_path, rows=5):
  log = TrainingLog(tmp_path, tensorboard=False)
  for i in range(1, rows + 1):
    row = {key: 0.0 for key in COLUMNS}
    row.update(iteration=i, frames=4000 * i, episodes=3, episode_return=10.0 * i,
               success_rate=0.1 * i)
    log.write(row)
  log.close()


def test_run_weights_come_from_the_checkpoint_config(tmp_path):
  assert run_weights(tmp_path).obj_vel == -2.0  # no checkpoint: the paper's
  save_checkpoint(tmp_path / "checkpoint.pt", {
      "actor": {}, "iteration": 1, "frames": 1,
      "config": {"env": {"task_kwargs": {"reward_weights": {"obj_vel": -10.0}}}}})
  weights = run_weights(tmp_path)
  assert weights.obj_vel == -10.0 and weights.contact == 2.0


def test_the_curve_is_drawn_from_progress_csv(tmp_path):
  pytest.importorskip("matplotlib")
  _write_run(tmp_path)
  png = plot_learning_curve(tmp_path / "progress.csv", tmp_path / "curve.png", run_weights(tmp_path))
  data = (tmp_path / "curve.png").read_bytes()
  assert png == tmp_path / "curve.png" and data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_a_curriculum_run_weighs_each_row_with_its_stage(tmp_path):
  save_checkpoint(tmp_path / "checkpoint.pt", {
      "actor": {}, "iteration": 1, "frames": 1,
      "config": {"env": {"task_kwargs": {"reward_weights": {"obj_vel": -10.0}}},
                 "curriculum": [{"until_frames": 8000,
                                 "task_kwargs": {"reward_weights": {"obj_vel": -2.0}}}]}})
  stages = run_weight_stages(tmp_path)
  assert [end for end, _ in stages] == [8000, float("inf")]
  assert run_weights(tmp_path).obj_vel == -10.0  # after the curriculum
  rows = [{"frames": str(4000 * i)} for i in range(1, 5)]
  assert [w.obj_vel for w in weights_of_rows(rows, stages)] == [-2.0, -2.0, -10.0, -10.0]
  pytest.importorskip("matplotlib")
  _write_run(tmp_path)
  plot_learning_curve(tmp_path / "progress.csv", tmp_path / "curve.png", stages)
  assert (tmp_path / "curve.png").read_bytes()[:4] == b"\x89PNG"
