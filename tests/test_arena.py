"""Arena: ground, cameras, and offscreen frames from each camera."""

import numpy as np
import pytest

from graspsuite.entities.arena import CAMERAS
from tests.conftest import make_world


def _render_or_skip(physics, camera):
  try:
    return physics.render(height=96, width=128, camera_id=camera)
  except Exception as error:  # pylint: disable=broad-except
    # No OpenGL (EGL/OSMesa) on this machine: nothing to test here.
    pytest.skip(f"offscreen rendering unavailable: {error}")


@pytest.fixture(scope="module")
def world():
  return make_world("arm")


def test_arena_has_three_named_cameras(world):
  _, task = world
  assert set(task.arena.cameras) == {"front", "side", "top"} == set(CAMERAS)


@pytest.mark.parametrize("camera", sorted(CAMERAS))
def test_each_camera_renders_a_frame_showing_the_scene(world, camera):
  env, _ = world
  frame = _render_or_skip(env.physics, camera)
  assert frame.shape == (96, 128, 3) and frame.dtype == np.uint8
  # Not a blank image: the ground, the robot and the sky differ in colour.
  assert frame.std() > 10.0


def test_cameras_see_the_hand_move(world):
  env, task = world
  physics = env.physics
  task.place_hand(physics, (0.45, -0.2), 0.0)
  physics.forward()
  before = _render_or_skip(physics, "top").astype(float)
  task.place_hand(physics, (0.45, 0.2), 0.0)
  physics.forward()
  after = _render_or_skip(physics, "top").astype(float)
  assert np.abs(after - before).mean() > 1.0
