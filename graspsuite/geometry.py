"""Geometry shared by entities and tasks (NumPy and a compiled kernel; no MuJoCo here)."""

from __future__ import annotations

import itertools

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)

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
  return offset_box_key_points(np.asarray(centre, dtype=float),
                               np.ascontiguousarray(rotation, dtype=float).reshape(3, 3),
                               np.zeros(3), np.asarray(half_extents, dtype=float))


@numba.njit(cache=True)
def offset_box_key_points(origin, rotation, offset, half_extents):
  """Key points (27, 3) of a box centred at ``origin + rotation @ offset``.

  ``rotation``: (3, 3) box frame (a body's rotation); ``offset``: the box
  centre in that frame (a prop's bounding-box offset). Compiled: this runs
  every control step (numba freezes :data:`KEY_POINT_GRID` into it).
  """
  centre = np.empty(3)
  for i in range(3):
    centre[i] = origin[i] + (rotation[i, 0] * offset[0] + rotation[i, 1] * offset[1]
                             + rotation[i, 2] * offset[2])
  grid = KEY_POINT_GRID
  points = np.empty((grid.shape[0], 3))
  for p in range(grid.shape[0]):
    lx, ly, lz = (grid[p, 0] * half_extents[0], grid[p, 1] * half_extents[1],
                  grid[p, 2] * half_extents[2])
    for i in range(3):
      points[p, i] = centre[i] + rotation[i, 0] * lx + rotation[i, 1] * ly + rotation[i, 2] * lz
  return points


def key_point_kind(index):
  """'vertex', 'edge', 'face' or 'centre' for a row of :data:`KEY_POINT_GRID`."""
  zeros = int(np.sum(KEY_POINT_GRID[index] == 0.0))
  return ("vertex", "edge", "face", "centre")[zeros]


def yaw_rotation(yaw):
  """Rotation matrix about world z."""
  c, s = np.cos(yaw), np.sin(yaw)
  return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
