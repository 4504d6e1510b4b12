"""Pure-numpy geometry shared by entities and tasks (no MuJoCo here)."""

from __future__ import annotations

import itertools

import numpy as np

# The 27 geometry key points of a box in units of its half extents: every
# combination of -1, 0, +1 per axis. Rows with no zero are the 8 vertices, one
# zero the 12 edge centres, two zeros the 6 face centres, and (0, 0, 0) the centre.
KEY_POINT_GRID = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=3)))
NUM_KEY_POINTS = len(KEY_POINT_GRID)  # 27


def box_key_points(centre, rotation, half_extents):
  """World positions (27, 3) of a box's key points.

  Args:
    centre: (3,) box centre in the world frame.
    rotation: (3, 3) rotation matrix of the box frame (columns are its axes),
      or anything reshapeable to it (MuJoCo's row-major ``xmat``).
    half_extents: (3,) half sizes along the box axes.
  """
  rotation = np.asarray(rotation, dtype=float).reshape(3, 3)
  local = KEY_POINT_GRID * np.asarray(half_extents, dtype=float)
  return np.asarray(centre, dtype=float) + local @ rotation.T


def key_point_kind(index):
  """'vertex', 'edge', 'face' or 'centre' for a row of :data:`KEY_POINT_GRID`."""
  zeros = int(np.sum(KEY_POINT_GRID[index] == 0.0))
  return ("vertex", "edge", "face", "centre")[zeros]


def yaw_rotation(yaw):
  """Rotation matrix about world z."""
  c, s = np.cos(yaw), np.sin(yaw)
  return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
