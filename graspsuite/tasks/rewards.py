"""The paper's six-term grasp reward (section Reward Design), as pure functions.

    r = w1 r_distTips + w2 r_vector + w3 r_contact + w4 r_topology
        + w5 p_collision + w6 p_objVel,   (w1..w6) = (1, 1, 2, 10, -1, -2)

The functions take plain arrays so that each term can be checked on
constructed states; the per-point loops are compiled (numba), as NumPy's
per-call overhead dominates at these sizes (4 hand points, 27 key points).
:class:`~graspsuite.tasks.grasp.GraspTask` feeds them from the simulation
every control step.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)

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


@numba.njit(cache=True)
def nearest_distances(points, targets):
  """Distance from each of ``points`` (n, 3) to its nearest of ``targets`` (m, 3)."""
  out = np.empty(points.shape[0])
  for i in range(points.shape[0]):
    best = np.inf
    for j in range(targets.shape[0]):
      dx = points[i, 0] - targets[j, 0]
      dy = points[i, 1] - targets[j, 1]
      dz = points[i, 2] - targets[j, 2]
      best = min(best, dx * dx + dy * dy + dz * dz)
    out[i] = math.sqrt(best)
  return out


@numba.njit(cache=True)
def dist_tips(hand_points, object_points):
  """exp(-sum_i min_j |X_i - Y_j|) over the 4 hand key points X and object key points Y."""
  return math.exp(-nearest_distances(hand_points, object_points).sum())


@numba.njit(cache=True)
def vector_alignment(hand_points, hand_normals, object_centre):
  """mean_i U_i . N_i, U_i the unit vector from hand key point i to the object centre."""
  total = 0.0
  for i in range(hand_points.shape[0]):
    ux = object_centre[0] - hand_points[i, 0]
    uy = object_centre[1] - hand_points[i, 1]
    uz = object_centre[2] - hand_points[i, 2]
    length = max(math.sqrt(ux * ux + uy * uy + uz * uz), 1e-9)
    total += (ux * hand_normals[i, 0] + uy * hand_normals[i, 1] + uz * hand_normals[i, 2]) / length
  return total / hand_points.shape[0]


# Outcomes of _facet_test.
_NO_CANDIDATE, _FACETS_HOLD, _FACETS_STALE = 0, 1, 2
# Below this |(b - a) x (c - a)| (m^2) a vertex triple is taken as collinear.
_COLLINEAR = 1e-12


@numba.njit(cache=True)
def _plane(vertices, a, b, c):
  """Unit normal (b - a) x (c - a), offset (n . x + offset = 0 on the plane) and
  the cross product's length, of the triangle of vertices a, b, c."""
  ux, uy, uz = (vertices[b, 0] - vertices[a, 0], vertices[b, 1] - vertices[a, 1],
                vertices[b, 2] - vertices[a, 2])
  vx, vy, vz = (vertices[c, 0] - vertices[a, 0], vertices[c, 1] - vertices[a, 1],
                vertices[c, 2] - vertices[a, 2])
  nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
  length = math.sqrt(nx * nx + ny * ny + nz * nz)
  if length <= _COLLINEAR:
    return 0.0, 0.0, 0.0, 0.0, length
  nx, ny, nz = nx / length, ny / length, nz / length
  return nx, ny, nz, -(nx * vertices[a, 0] + ny * vertices[a, 1] + nz * vertices[a, 2]), length


@numba.njit(cache=True)
def _facet_test(points, vertices, facets, tolerance, inside):
  """Fills ``inside`` from the hull faces ``facets`` (k, 3 vertex indices, outward).

  Returns _NO_CANDIDATE if no point lies in the vertices' bounding box (the
  faces are not looked at), _FACETS_STALE if a face collapsed or a vertex
  lies outside a face's plane (the triangulation no longer bounds the hull),
  else _FACETS_HOLD.
  """
  inside[:] = False
  low = np.empty(3)
  high = np.empty(3)
  for axis in range(3):
    low[axis] = vertices[:, axis].min() - tolerance
    high[axis] = vertices[:, axis].max() + tolerance
  candidate = np.zeros(points.shape[0], dtype=np.bool_)
  any_candidate = False
  for p in range(points.shape[0]):
    candidate[p] = (low[0] <= points[p, 0] <= high[0] and low[1] <= points[p, 1] <= high[1]
                    and low[2] <= points[p, 2] <= high[2])
    any_candidate = any_candidate or candidate[p]
  if not any_candidate:
    return _NO_CANDIDATE
  if facets.shape[0] < 4:
    return _FACETS_STALE
  planes = np.empty((facets.shape[0], 4))
  for f in range(facets.shape[0]):
    a, b, c = facets[f, 0], facets[f, 1], facets[f, 2]
    nx, ny, nz, offset, length = _plane(vertices, a, b, c)
    if length <= _COLLINEAR:
      return _FACETS_STALE
    for v in range(vertices.shape[0]):
      if nx * vertices[v, 0] + ny * vertices[v, 1] + nz * vertices[v, 2] + offset > tolerance:
        return _FACETS_STALE
    planes[f, 0], planes[f, 1], planes[f, 2], planes[f, 3] = nx, ny, nz, offset
  for p in range(points.shape[0]):
    if candidate[p]:
      inside[p] = True
      for f in range(facets.shape[0]):
        if (planes[f, 0] * points[p, 0] + planes[f, 1] * points[p, 1]
            + planes[f, 2] * points[p, 2] + planes[f, 3]) > tolerance:
          inside[p] = False
          break
  return _FACETS_HOLD


@numba.njit(cache=True)
def supporting_facets(vertices, tolerance):
  """Every vertex triple whose plane supports the set (all vertices on one side,
  within ``tolerance``), ordered so that its normal points out: (k, 3).

  Their half-spaces intersect to the convex hull: each face of the hull is
  such a triple's plane (a face with more than three vertices appears once per
  triple), and any other supporting plane only repeats what the faces bound.
  Empty when the set is flat (every vertex within ``tolerance`` of one plane)
  and so bounds no volume. O(m^4) for m vertices: for the hand's 13 that is a
  few microseconds, where building a Qhull hull costs about a hundred.
  """
  count = vertices.shape[0]
  facets = np.empty((max(count * (count - 1) * (count - 2) // 6, 1), 3), dtype=np.int64)
  found = 0
  for a in range(count):
    for b in range(a + 1, count):
      for c in range(b + 1, count):
        nx, ny, nz, offset, length = _plane(vertices, a, b, c)
        if length <= _COLLINEAR:
          continue  # no plane
        above = below = False
        for v in range(count):
          distance = nx * vertices[v, 0] + ny * vertices[v, 1] + nz * vertices[v, 2] + offset
          if distance > tolerance:
            above = True
          elif distance < -tolerance:
            below = True
          if above and below:
            break
        if above and below:
          continue  # vertices on both sides: not a face
        if not above and not below:
          return np.zeros((0, 3), dtype=np.int64)  # every vertex on this plane: flat
        if above:
          facets[found, 0], facets[found, 1], facets[found, 2] = a, c, b  # flip outward
        else:
          facets[found, 0], facets[found, 1], facets[found, 2] = a, b, c
        found += 1
  return facets[:found].copy()


class ConvexHullTest:
  """Point-in-convex-hull tests for a moving vertex set, reusing the facets.

  The hand's hull changes shape every step, but its facet structure (which
  vertex triples form the faces) changes only now and then, when a finger
  moves far enough. The test keeps the last set of faces and, at each call,
  recomputes the face planes (half-spaces) from the current vertices and
  checks that every vertex still lies inside all of them: planes through
  vertex triples that all support the vertex set, and that include every
  face, bound exactly the set's convex hull. When the check fails the faces
  are found again (:func:`supporting_facets`, compiled). A flat (degenerate)
  hull contains nothing. Points outside the vertices' bounding box are
  rejected first, so nothing else runs while the hand is away from the object.
  """

  def __init__(self, tolerance=1e-9):
    self._tolerance = float(tolerance)
    self._facets = np.zeros((0, 3), dtype=np.int64)
    self.rebuilds = 0  # face searches that found a hull (for tests and benchmarks)

  @property
  def facets(self):
    """The current faces (k, 3 vertex indices, outward)."""
    return self._facets

  @property
  def tolerance(self):
    return self._tolerance

  def with_faces(self, compute, vertices):
    """``compute(facets, fresh_facets)`` for a compiled kernel that runs the
    facet test and returns a tuple, ``done`` first (False: the faces went
    stale). When they did, finds them anew from ``vertices()`` (a callable:
    read only then) and runs ``compute`` again with ``fresh_facets=True``,
    where stale faces mean a flat hull. Returns ``compute``'s result."""
    result = compute(self._facets, False)
    if result[0]:
      return result
    self.refresh(vertices())
    return compute(self._facets, True)

  def contains(self, points, vertices):
    """Boolean mask of ``points`` (n, 3) inside the hull of ``vertices`` (m, 3)."""
    points = np.ascontiguousarray(points, dtype=float)
    vertices = np.ascontiguousarray(vertices, dtype=float)
    inside = np.empty(len(points), dtype=bool)  # _facet_test clears it first
    # Stale fresh faces: a flat hull, and _facet_test left nothing inside.
    self.with_faces(lambda facets, fresh: (
        _facet_test(points, vertices, facets, self._tolerance, inside) != _FACETS_STALE
        or fresh,), lambda: vertices)
    return inside

  def refresh(self, vertices):
    """Finds the faces of ``vertices`` anew (after a test found them stale)."""
    self.adopt(supporting_facets(np.ascontiguousarray(vertices, dtype=float), self._tolerance))

  def adopt(self, facets):
    """Takes faces that :func:`supporting_facets` found elsewhere (a batch
    kernel that found this test's faces stale), as :meth:`refresh` would."""
    self._facets = facets
    if facets.shape[0]:
      self.rebuilds += 1


def points_in_hull(points, hull_vertices, tolerance=1e-9):
  """Boolean mask of ``points`` inside the convex hull of ``hull_vertices``
  (one-off; :class:`ConvexHullTest` reuses facets across calls)."""
  return ConvexHullTest(tolerance).contains(points, hull_vertices)


def topology(object_points, hull_vertices, hull_test=None):
  """n_in / N_p: the share of object key points inside the hand's convex hull.

  ``hull_test``: a :class:`ConvexHullTest` to reuse across steps (else a new one).
  """
  hull_test = ConvexHullTest() if hull_test is None else hull_test
  inside = hull_test.contains(object_points, hull_vertices)
  return float(np.count_nonzero(inside) / len(object_points))


@numba.njit(cache=True)
def _reward_terms_kernel(hand_points, hand_normals, hull_vertices, facets, fresh_facets, tolerance,
                         object_points, object_centre, inner_contacts, outer_contacts,
                         object_velocity, out):
  """Fills ``out`` (6,) with the six terms. Returns False, leaving ``out``
  unfinished, if the hull's faces went stale: the caller finds them anew and
  calls again with ``fresh_facets=True`` (then stale faces mean a flat hull,
  which contains nothing)."""
  inside = np.empty(object_points.shape[0], dtype=np.bool_)
  if _facet_test(object_points, hull_vertices, facets, tolerance, inside) == _FACETS_STALE:
    if not fresh_facets:
      return False
    inside[:] = False
  out[0] = dist_tips(hand_points, object_points)
  out[1] = vector_alignment(hand_points, hand_normals, object_centre)
  out[2] = inner_contacts
  out[3] = np.count_nonzero(inside) / object_points.shape[0]
  out[4] = outer_contacts
  vx, vy, vz = object_velocity[0], object_velocity[1], object_velocity[2]
  out[5] = math.sqrt(vx * vx + vy * vy + vz * vz)
  return True


def reward_terms(hand_points, hand_normals, hull_vertices, object_points, object_centre,
                 inner_contacts, outer_contacts, object_velocity, hull_test=None):
  """All six unweighted terms, in :data:`TERM_NAMES` order, as an array: one
  compiled call per step (two when the hull's faces must be found anew).

  ``hull_test``: a :class:`ConvexHullTest` whose faces are reused across steps
  (else a new one).
  """
  hull_test = ConvexHullTest() if hull_test is None else hull_test
  hand_points, hand_normals, hull_vertices, object_points, object_centre, object_velocity = (
      np.ascontiguousarray(a, dtype=float) for a in (
          hand_points, hand_normals, hull_vertices, object_points, object_centre,
          object_velocity))
  out = np.empty(len(TERM_NAMES))
  inner, outer = float(inner_contacts), float(outer_contacts)
  hull_test.with_faces(
      lambda facets, fresh: (_reward_terms_kernel(
          hand_points, hand_normals, hull_vertices, facets, fresh, hull_test.tolerance,
          object_points, object_centre, inner, outer, object_velocity, out),),
      lambda: hull_vertices)
  return out
