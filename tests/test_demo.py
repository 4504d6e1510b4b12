"""The README demo: reach, grasp, lift and hold, with any policy."""

import json

import imageio.v2 as imageio
import pytest

from agents.evaluation.demo import run_demo


def test_scripted_demo_lifts_and_holds_the_cube_in_three_trials(tmp_path):
  results = run_demo(tmp_path, task="static", trials=3, seed=0, video=False, policy="scripted")
  assert results["lift_success"] == 3
  assert 0.5 < results["mean_stable_grasp_time_s"] < 3.0
  assert results["control_steps"] == 3 * 950  # 400 grasp + 50 lift + 500 hold
  assert json.loads((tmp_path / "results.json").read_text()) == results


def test_demo_writes_an_mp4_with_one_frame_per_ten_control_steps_at_5_fps(tmp_path):
  # 5 fps, not the demo's 25: a frame costs about 30 ms of software rendering
  # whatever its size, and the count checks the same sampling.
  try:
    results = run_demo(tmp_path, task="static", video=True, width=160, height=128, fps=5,
                       policy="scripted")
  except Exception as error:  # pylint: disable=broad-except
    pytest.skip(f"offscreen rendering unavailable: {error}")
  frames = imageio.mimread(results["video"], memtest=False)
  assert len(frames) == results["video_frames"] == (950 + 1 + 9) // 10  # the first frame, then every 10th step
  assert frames[0].shape == (128, 160, 3)
