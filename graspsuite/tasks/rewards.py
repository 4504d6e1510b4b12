"""The paper's six-term grasp reward (section Reward Design), as pure functions.

    r = w1 r_distTips + w2 r_vector + w3 r_contact + w4 r_topology
        + w5 p_collision + w6 p_objVel,   (w1..w6) = (1, 1, 2, 10, -1, -2)

The functions take plain arrays so that each term can be checked on
constructed states; :class:`~graspsuite.tasks.grasp.GraspTask` feeds them
from the simulation every control step.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import ConvexHull, QhullError

TERM_NAMES = ("dist_tips", "vector", "contact", "topology", "collision", "obj_vel")


@dataclasses.dataclass(frozen=True)
class RewardWeights:
  """Weights of the reward terms; set one to 0 to ablate it (paper Table II)."""
  dist_tips: float = 1.0
  vector: float = 1.0
  contact: float = 2.0
  topology: float = 10.0
  collision: float = -1.0
  obj_vel: float = -2.0

  def as_array(self):
    return np.array([getattr(self, name) for name in TERM_NAMES])

  @classmethod
  def from_mapping(cls, mapping):
    """Weights from a dict; unknown names raise a ValueError naming the valid ones."""
    mapping = dict(mapping or {})
    unknown = sorted(set(mapping) - set(TERM_NAMES))
    if unknown:
      raise ValueError(f"unknown reward terms {unknown}; valid terms: {', '.join(TERM_NAMES)}")
    return cls(**{name: float(value) for name, value in mapping.items()})


def dist_tips(hand_points, object_points):
  """exp(-sum_i min_j |X_i - Y_j|) over the 4 hand key points X and object key points Y."""
  distances = np.linalg.norm(hand_points[:, None, :] - object_points[None, :, :], axis=-1)
  return float(np.exp(-distances.min(axis=1).sum()))


def vector_alignment(hand_points, hand_normals, object_centre):
  """mean_i U_i . N_i, U_i the unit vector from hand key point i to the object centre."""
  towards = object_centre - hand_points
  towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-9)
  return float(np.mean(np.sum(towards * hand_normals, axis=1)))


def points_in_hull(points, hull_vertices, tolerance=1e-9):
  """Boolean mask of ``points`` inside the convex hull of ``hull_vertices``.

  A flat (degenerate) hull contains nothing. Points outside the hull's
  bounding box are rejected first, so the hull is only built when needed
  (while the hand is away from the object, never).
  """
  inside = np.zeros(len(points), dtype=bool)
  candidates = np.all((points >= hull_vertices.min(axis=0) - tolerance)
                      & (points <= hull_vertices.max(axis=0) + tolerance), axis=1)
  if not candidates.any():
    return inside
  try:
    hull = ConvexHull(hull_vertices)
  except QhullError:
    return inside
  # Facet equations n . x + c <= 0 inside (outward normals).
  inside[candidates] = np.all(points[candidates] @ hull.equations[:, :3].T + hull.equations[:, 3]
                              <= tolerance, axis=1)
  return inside


def topology(object_points, hull_vertices):
  """n_in / N_p: the share of object key points inside the hand's convex hull."""
  return float(np.count_nonzero(points_in_hull(object_points, hull_vertices)) / len(object_points))


def reward_terms(hand_points, hand_normals, hull_vertices, object_points, object_centre,
                 inner_contacts, outer_contacts, object_velocity):
  """All six unweighted terms, in :data:`TERM_NAMES` order, as an array."""
  return np.array([
      dist_tips(hand_points, object_points),
      vector_alignment(hand_points, hand_normals, object_centre),
      float(inner_contacts),
      topology(object_points, hull_vertices),
      float(outer_contacts),
      float(np.linalg.norm(object_velocity)),
  ])
