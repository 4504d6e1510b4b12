"""Box key points: the paper's 27 geometry key points."""

import collections

import mujoco
import numpy as np

from graspsuite import geometry


def test_key_point_grid_has_vertices_edges_faces_and_centre():
  kinds = collections.Counter(geometry.key_point_kind(i) for i in range(geometry.NUM_KEY_POINTS))
  assert kinds == {"vertex": 8, "edge": 12, "face": 6, "centre": 1}


def test_key_points_of_a_turned_box_at_a_known_pose():
  centre = np.array([0.5, -0.2, 0.1])
  half = np.array([0.1, 0.05, 0.02])
  rotation = geometry.yaw_rotation(np.pi / 2)  # box x along world y
  points = geometry.box_key_points(centre, rotation, half)
  assert points.shape == (27, 3)
  expected = set()
  for i in (-1, 0, 1):
    for j in (-1, 0, 1):
      for k in (-1, 0, 1):
        # Box axes x, y, z map to world y, -x, z.
        expected.add((round(0.5 - j * 0.05, 9), round(-0.2 + i * 0.1, 9), round(0.1 + k * 0.02, 9)))
  assert {tuple(np.round(p, 9)) for p in points} == expected
  np.testing.assert_allclose(points.mean(axis=0), centre, atol=1e-12)
  centre_index = [i for i in range(27) if geometry.key_point_kind(i) == "centre"][0]
  np.testing.assert_allclose(points[centre_index], centre)


def test_offset_box_key_points_match_the_rotated_grid():
  rng = np.random.default_rng(0)
  quaternion = rng.normal(size=4)
  rotation = np.empty(9)
  mujoco.mju_quat2Mat(rotation, quaternion / np.linalg.norm(quaternion))
  rotation = rotation.reshape(3, 3)
  origin, offset, half = rng.normal(size=3), np.array([0.0, 0.01, 0.02]), np.array([0.1, 0.2, 0.3])
  expected = origin + rotation @ offset + (geometry.KEY_POINT_GRID * half) @ rotation.T
  np.testing.assert_allclose(geometry.offset_box_key_points(origin, rotation, offset, half),
                             expected, atol=1e-14)
