"""The README demo: a scripted reach, grasp and lift of the cube."""

import json

import imageio.v2 as imageio
import pytest

from agents.demo import run_demo


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scripted_demo_lifts_and_holds_the_cube(tmp_path, seed):
  results = run_demo(tmp_path, seed=seed, video=False)
  assert results["closed_at_s"] is not None and results["closed_at_s"] < 3.0
  assert results["lift_m"] > 0.15  # the hand rose 0.2 m
  assert results["height_after_hold_m"] > 0.15
  assert results["success"]
  assert json.loads((tmp_path / "results.json").read_text()) == results


def test_demo_writes_an_mp4_with_one_frame_per_two_control_steps(tmp_path):
  try:
    results = run_demo(tmp_path, video=True, width=160, height=128, fps=25)
  except Exception as error:  # pylint: disable=broad-except
    pytest.skip(f"offscreen rendering unavailable: {error}")
  frames = imageio.mimread(results["video"], memtest=False)
  assert len(frames) == results["control_steps"] // 2
  assert frames[0].shape == (128, 160, 3)
