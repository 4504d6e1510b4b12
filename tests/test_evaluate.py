"""Evaluation of Table I and III, the action plot, and rendering to video."""

import json

import imageio.v2 as imageio
import numpy as np
import pytest

from agents.evaluation.protocol import (UNSEEN_PROPS, evaluate, main, markdown_tables,
                                        recovery_curves, recovery_time_with_breaks, summarize)
from agents.evaluation.render import render
from agents.evaluation.video import VideoRecorder
from agents.training.config import load_config
from agents.training.loop import train
from graspsuite.tasks.grasp_world import CONTROL_TIMESTEP
from graspsuite.tasks.scenarios import TABLE_I_ROWS
from tests.test_ppo import TINY


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
  out = tmp_path_factory.mktemp("policy")
  train(load_config(overrides=TINY + ["collector.total_frames=200", f"logging.output_dir={out}"]),
        progress=False)
  return out / "checkpoint.pt"


def test_a_trial_a_row_fills_every_row_and_column_of_tables_i_and_iii(checkpoint, tmp_path):
  summary = evaluate("trained", str(checkpoint), trials=1, workers=1, output=tmp_path,
                     progress=False)
  assert list(summary["rows"]) == list(TABLE_I_ROWS)
  for result in summary["rows"].values():
    assert result["trials"] == 1
    for key in ("lift", "shake_12", "shake_15"):
      assert 0.0 <= result[key] <= 1.0
    assert len(result["peak_torques"]) == 3 and len(result["peak_velocities"]) == 3
    assert all(0 <= p <= 2.0 for p in result["peak_torques"])
    assert all(0 <= p <= 1.0 for p in result["peak_velocities"])
  table = (tmp_path / "evaluation.md").read_text()
  for title in ("Static Target Grasp", "Dynamic Grasp (8N, 0.3s)", "Dynamic Re-grasp", "Table III",
                "| Limit | 2 | 2 | 2 | 1 | 1 | 1 |"):
    assert title in table
  data = json.loads((tmp_path / "evaluation.json").read_text())
  assert len(data["trials"]) == len(TABLE_I_ROWS)
  assert (tmp_path / "actions_static.png").stat().st_size > 10_000
  assert (tmp_path / "recovery_times.png").stat().st_size > 10_000


def _record(recovery_time, lift=True):
  return {"lift": lift, "shake_12": lift, "shake_15": False, "recovery_time": recovery_time,
          "peak_torques": [1.0, 1.0, 1.0], "peak_velocities": [0.5, 0.5, 0.5],
          "terminated_by": None if lift else "dropped"}


def test_recovery_is_summarised_by_mean_median_and_tail():
  # Nine quick recoveries and one slow one: the mean doubles, the median does not.
  records = [_record(0.5)] * 9 + [_record(5.5), _record(None, lift=False)]
  result = summarize(records)
  assert result["recovered_trials"] == 10 and result["lift"] == 10 / 11
  assert result["recovery_time"] == pytest.approx(1.0)
  assert result["recovery_time_median"] == pytest.approx(0.5)
  assert result["recovery_time_p90"] == pytest.approx(1.0)  # 0.5 + 0.1 * (5.5 - 0.5)
  assert result["terminations"] == {"None": 10, "dropped": 1}
  table = markdown_tables({"rows": {"static": summarize(records),
                                    "close_finger_regrasp": result}}, "test")
  assert "| Close Fingers Re-grasp | 10 | 1.00 | 0.50 | 1.00 |" in table
  assert "| Static Target Grasp | 10 |" not in table  # no recovery on rows without a failure
  assert summarize([_record(None)])["recovery_time_median"] is None


def test_the_failure_table_counts_how_the_trials_without_a_lift_ended():
  lifted = _record(None)
  stopped = dict(_record(None, lift=False), terminated_by="joint_limit")
  timed_out = dict(_record(None, lift=False), terminated_by=None)  # no grasp, no early end
  static = summarize([lifted] * 7 + [stopped] * 2 + [timed_out])
  can = summarize([lifted, dict(_record(None, lift=False))])  # dropped
  assert static["failures"]["joint_limit"] == 2 and static["failures"]["None"] == 1
  assert sum(static["failures"].values()) == 3  # the lifted trials are not counted
  table = markdown_tables({"rows": {"static": static}, "props": {"can": can}}, "test")
  assert ("| | trials without a lift | arm joint limit | dropped | ran to the end |"
          in table)  # the columns some trial ended by, nothing else
  assert "| Static Target Grasp | 3 | 2 | 0 | 1 |" in table
  assert "| can | 1 | 0 | 1 | 0 |" in table
  assert "without a lift" not in markdown_tables({"rows": {"static": summarize([lifted])}}, "t")


def test_recovery_curves_count_every_trial_of_a_row():
  records = [dict(_record(t), row="close_finger_regrasp", prop=None) for t in (0.5, 2.0, 0.25)]
  records += [dict(_record(None, lift=False), row="close_finger_regrasp", prop=None),
              dict(_record(1.0), row="close_finger_regrasp", prop="can"),  # a prop trial: not a row's
              dict(_record(None), row="static", prop=None)]
  curves = recovery_curves(records, ("static", "close_finger_regrasp"))
  assert list(curves) == ["close_finger_regrasp"]  # rows without a failure event have none
  times, shares = curves["close_finger_regrasp"]
  np.testing.assert_allclose(times, [0.25, 0.5, 2.0])
  np.testing.assert_allclose(shares, [0.25, 0.5, 0.75])  # the fourth trial never recovered


def test_scripted_baseline_row_and_unseen_props(tmp_path):
  summary = evaluate("scripted", trials=1, workers=1, rows=("static",), props=True,
                     output=tmp_path, plot=False, progress=False)
  assert summary["rows"]["static"]["lift"] == 1.0
  assert set(summary["props"]) == set(UNSEEN_PROPS)
  assert "Unseen objects" in (tmp_path / "evaluation.md").read_text()


def test_the_results_record_against_what_the_stable_grasp_test_measured(tmp_path, capsys):
  assert main(["--policy", "scripted", "--trials", "1", "--rows", "close_finger_regrasp",
               "--stable-speed-frame", "world", "--workers", "1", "--no-plot",
               "--output", str(tmp_path)]) == 0
  summary = json.loads((tmp_path / "evaluation.json").read_text())["summary"]
  assert summary["task_kwargs"]["stable_speed_frame"] == "world"
  assert summary["task_kwargs"]["stable_break_steps"] == 2  # the protocol's default, recorded
  assert summary["rows"]["close_finger_regrasp"]["trials"] == 1
  capsys.readouterr()
  with pytest.raises(SystemExit):
    main(["--stable-speed-frame", "palm"])
  assert "invalid choice: 'palm'" in capsys.readouterr().err


def test_a_lift_test_runs_no_shakes_and_leaves_their_cells_blank(tmp_path, capsys):
  # --test lift: the trial ends after the lift's hold (GRASP_STEPS + 50 + 500
  # steps at most), its shakes unrun, so the table shows "-" for them, not 0 %.
  assert main(["--policy", "scripted", "--trials", "1", "--rows", "static", "--test", "lift",
               "--workers", "1", "--no-plot", "--output", str(tmp_path)]) == 0
  evaluation = json.loads((tmp_path / "evaluation.json").read_text())
  assert evaluation["summary"]["task_kwargs"]["test"] == "lift"
  (trial,) = evaluation["trials"]
  assert trial["lift"] and not trial["shake_12"] and trial["steps"] <= 400 + 50 + 500
  table = (tmp_path / "evaluation.md").read_text()
  assert "| Static Target Grasp | 100% | - | - |" in table
  capsys.readouterr()


def test_one_run_rescores_the_recovery_time_under_every_tolerance(tmp_path):
  # One trial (the scripted baseline's dynamic re-grasp, whose grasp the
  # move-out push ends) scored by the task with k = 0 and with k = 2: either
  # run's recorded tests give both runs' recovery times.
  records = {}
  for breaks in (0, 2):
    evaluate("scripted", None, trials=1, seed=3, workers=1, rows=("dynamic_regrasp",), plot=False,
             progress=False, task_kwargs={"stable_break_steps": breaks},
             output=tmp_path / str(breaks))
    data = json.loads((tmp_path / str(breaks) / "evaluation.json").read_text())
    records[breaks] = data["trials"][0]
  assert records[0]["recovery_time"] is not None and records[0]["lift"]
  for record in records.values():
    assert record["stable_runs"] == records[0]["stable_runs"]  # the tolerance changes no physics
    for breaks in (0, 2):
      assert recovery_time_with_breaks(record, breaks) == pytest.approx(
          records[breaks]["recovery_time"], abs=1e-9)
  summary = data["summary"]["rows"]["dynamic_regrasp"]["recovery_time_by_breaks"]
  assert summary["2"]["mean"] == pytest.approx(records[2]["recovery_time"])
  assert summary["0"]["recovered_trials"] == 1
  # The same trial with its held grasp's test failing for one step 50 steps
  # in: a tolerance of 2 bridges the break, the strict reading restarts after it.
  runs = records[0]["stable_runs"]
  passed, held = runs[-1]
  assert passed and held > 100, runs  # the trial ends holding the cube
  broken = dict(records[0], stable_runs=runs[:-1] + [[1, 50], [0, 1], [1, held - 51]])
  assert recovery_time_with_breaks(broken, 2) == pytest.approx(records[2]["recovery_time"])
  assert recovery_time_with_breaks(broken, 0) == pytest.approx(
      records[0]["recovery_time"] + 51 * CONTROL_TIMESTEP)


def test_render_writes_the_expected_number_of_frames(tmp_path):
  try:
    path, frames, metrics = render("static", "random", seed=0, width=96, height=80, fps=10,
                                   output=tmp_path / "random.mp4")
  except Exception as error:  # pylint: disable=broad-except
    pytest.skip(f"offscreen rendering unavailable: {error}")
  assert frames == (metrics["steps"] + 1 + 4) // 5  # the first frame plus every fifth step
  assert len(imageio.mimread(path, memtest=False)) == frames


def test_a_strip_takes_evenly_spaced_frames_up_to_the_time_asked(tmp_path):
  recorder = VideoRecorder(fps=10)
  recorder.frames = [np.full((2, 3, 3), k, dtype=np.uint8) for k in range(100)]  # frame k: value k
  strip = imageio.imread(recorder.save_strip(tmp_path / "strip.png", count=4, seconds=6.0))
  assert strip.shape == (2, 12, 3)
  assert [int(strip[0, 3 * k, 0]) for k in range(4)] == [0, 20, 40, 60]  # 0, 2, 4 and 6 s
  whole = imageio.imread(recorder.save_strip(tmp_path / "whole.png", count=3))
  assert [int(whole[0, 3 * k, 0]) for k in range(3)] == [0, 50, 99]
  with pytest.raises(ValueError, match="at least one frame"):
    recorder.save_strip(tmp_path / "none.png", count=0)


def test_render_writes_a_strip_beside_the_video(tmp_path):
  try:
    render("static", "random", seed=0, width=48, height=32, fps=10, output=tmp_path / "s.mp4",
           strip=tmp_path / "strip.png", strip_frames=4, strip_seconds=6.0)
  except Exception as error:  # pylint: disable=broad-except
    pytest.skip(f"offscreen rendering unavailable: {error}")
  assert imageio.imread(tmp_path / "strip.png").shape == (32, 4 * 48, 3)
  with pytest.raises(ValueError, match="at least 1"):
    render("static", "random", output=tmp_path / "t.mp4", strip=tmp_path / "t.png", strip_frames=0)


def test_render_takes_the_ycb_meshes_from_the_folder_it_is_given(tmp_path):
  # The folder reaches the prop: a missing one is named before any frame.
  with pytest.raises(FileNotFoundError, match="nowhere"):
    render("static", "random", prop="can", ycb_root=tmp_path / "nowhere",
           output=tmp_path / "can.mp4")
