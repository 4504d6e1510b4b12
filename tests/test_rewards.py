"""Each reward term on constructed states with known answers."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull, QhullError

from graspsuite import geometry
from graspsuite.tasks import rewards

UNIT_CUBE_HULL = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)


def test_paper_weights_by_default():
  np.testing.assert_array_equal(rewards.RewardWeights().as_array(), [1, 1, 2, 10, -1, -2])


def test_weights_from_mapping_keep_the_rest_and_reject_unknown_terms():
  weights = rewards.RewardWeights.from_mapping({"topology": 0, "obj_vel": 0.0})
  np.testing.assert_array_equal(weights.as_array(), [1, 1, 2, 0, -1, 0])
  with pytest.raises(ValueError, match="dist_tips, vector, contact, topology, collision, obj_vel"):
    rewards.RewardWeights.from_mapping({"distance": 1.0})


def test_dist_tips_is_exp_of_summed_nearest_distances():
  hand = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
  objects = np.array([[0, 0, 0.1], [1, 0, 0.2], [5, 5, 5]])
  # Nearest: 0.1, 0.2, sqrt(1 + 0.01) to point 0, sqrt(0.81) = 0.9 to point 0.
  expected = np.exp(-(0.1 + 0.2 + np.sqrt(1.01) + 0.9))
  assert rewards.dist_tips(hand, objects) == pytest.approx(expected)
  assert rewards.dist_tips(objects[:1].repeat(4, 0), objects) == pytest.approx(1.0)


def test_vector_term_is_mean_cosine_to_the_centre():
  hand = np.zeros((4, 3))
  centre = np.array([1.0, 0, 0])
  normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])
  assert rewards.vector_alignment(hand, normals, centre) == pytest.approx((1 - 1 + 0 + np.sqrt(0.5)) / 4)


def test_exactly_four_of_27_key_points_inside_the_hull_give_4_over_27():
  # Key points of a 2 m box at the origin lie at -1, 0, +1 per axis. The hull
  # [-0.5, 1.5] x [-0.5, 0.5] x [-0.5, 1.5] holds the centre, two face centres
  # and one edge centre: exactly four of them.
  points = geometry.box_key_points(np.zeros(3), np.eye(3), np.ones(3))
  hull = np.array([[x, y, z] for x in (-0.5, 1.5) for y in (-0.5, 0.5) for z in (-0.5, 1.5)])
  inside = rewards.points_in_hull(points, hull)
  assert set(map(tuple, points[inside])) == {(0, 0, 0), (1, 0, 0), (0, 0, 1), (1, 0, 1)}
  assert rewards.topology(points, hull) == pytest.approx(4 / 27)


def test_points_on_and_outside_the_hull_and_degenerate_hulls():
  probes = np.array([[0.5, 0.5, 0.5], [1.0, 0.5, 0.5], [1.01, 0.5, 0.5], [-0.2, 0, 0]])
  np.testing.assert_array_equal(rewards.points_in_hull(probes, UNIT_CUBE_HULL),
                                [True, True, False, False])
  flat = UNIT_CUBE_HULL.copy()
  flat[:, 2] = 0.0
  assert not rewards.points_in_hull(probes, flat).any()


def test_reward_terms_collect_counts_and_speed():
  terms = rewards.reward_terms(
      hand_points=np.zeros((4, 3)), hand_normals=np.tile([1.0, 0, 0], (4, 1)),
      hull_vertices=UNIT_CUBE_HULL, object_points=np.array([[0.5, 0.5, 0.5], [3, 3, 3]]),
      object_centre=np.array([2.0, 0, 0]), inner_contacts=5, outer_contacts=2,
      object_velocity=np.array([0.3, 0.4, 0.0]))
  np.testing.assert_allclose(terms, [np.exp(-4 * np.sqrt(0.75)), 1.0, 5, 0.5, 2, 0.5])
  assert float(terms @ rewards.RewardWeights().as_array()) == pytest.approx(
      np.exp(-4 * np.sqrt(0.75)) + 1 + 10 + 5 - 2 - 1)


def _scipy_inside(points, vertices, tolerance=1e-9):
  """Reference: Qhull's facet equations of a freshly built hull."""
  try:
    hull = ConvexHull(vertices)
  except QhullError:
    return np.zeros(len(points), dtype=bool)
  return np.all(points @ hull.equations[:, :3].T + hull.equations[:, 3] <= tolerance, axis=1)


def test_reused_facets_match_a_fresh_hull_on_a_moving_vertex_set():
  # 13 vertices (four of them coplanar, like the palm corners) drift a little
  # every step, as the hand's hull does; 27 probes per step.
  rng = np.random.default_rng(0)
  vertices = rng.normal(size=(13, 3)) * 0.05
  test = rewards.ConvexHullTest()
  inside_total = 0
  steps = 1500
  for _ in range(steps):
    vertices = vertices + rng.normal(size=vertices.shape) * 0.002
    vertices[:4, 2] = 0.0
    probes = rng.normal(size=(27, 3)) * 0.04
    inside = test.contains(probes, vertices)
    np.testing.assert_array_equal(inside, _scipy_inside(probes, vertices))
    inside_total += inside.sum()
  assert inside_total > 5000  # the probes do fall inside, often
  # The triangulation was reused on most steps and rebuilt when it went stale.
  assert 0 < test.rebuilds < steps / 2


def test_hull_test_skips_the_hull_when_no_point_is_in_its_bounding_box():
  test = rewards.ConvexHullTest()
  far = np.full((27, 3), 5.0)
  assert not test.contains(far, UNIT_CUBE_HULL).any()
  assert test.rebuilds == 0
  assert test.contains(np.full((1, 3), 0.5), UNIT_CUBE_HULL).all()
  assert test.rebuilds == 1


def test_hull_faces_of_a_cube_are_its_six_faces_and_a_flat_set_has_none():
  facets = rewards.supporting_facets(UNIT_CUBE_HULL, 1e-9)
  # Each square face holds four vertex triples; no other triple supports the cube.
  assert facets.shape == (24, 3)
  centre = UNIT_CUBE_HULL.mean(axis=0)
  for a, b, c in UNIT_CUBE_HULL[facets]:
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal)
    assert np.isclose(np.abs(normal).max(), 1.0)  # axis-aligned: a face plane
    assert normal @ (a - centre) > 0  # ordered outward
  flat = UNIT_CUBE_HULL.copy()
  flat[:, 2] = 0.0
  assert rewards.supporting_facets(flat, 1e-9).shape == (0, 3)


def test_reward_terms_find_stale_faces_anew_and_match_the_term_functions():
  rng = np.random.default_rng(3)
  vertices = rng.normal(size=(13, 3)) * 0.05
  hull_test = rewards.ConvexHullTest()
  hand, normals = rng.normal(size=(4, 3)) * 0.05, rng.normal(size=(4, 3))
  for _ in range(300):
    vertices = vertices + rng.normal(size=vertices.shape) * 0.004
    points = rng.normal(size=(27, 3)) * 0.04
    velocity = rng.normal(size=3)
    terms = rewards.reward_terms(hand, normals, vertices, points, points.mean(0), 3, 1, velocity,
                                 hull_test)
    np.testing.assert_allclose(terms, [
        rewards.dist_tips(hand, points), rewards.vector_alignment(hand, normals, points.mean(0)),
        3, _scipy_inside(points, vertices).mean(), 1, np.linalg.norm(velocity)], rtol=1e-12)
  assert 0 < hull_test.rebuilds < 300


def test_nearest_distances_and_alignment_match_numpy():
  rng = np.random.default_rng(1)
  points, targets = rng.normal(size=(4, 3)), rng.normal(size=(27, 3))
  expected = np.linalg.norm(points[:, None] - targets[None], axis=-1).min(axis=1)
  np.testing.assert_allclose(rewards.nearest_distances(points, targets), expected, rtol=1e-12)
  assert rewards.dist_tips(points, targets) == pytest.approx(np.exp(-expected.sum()), rel=1e-12)
  normals = rng.normal(size=(4, 3))
  centre = rng.normal(size=3)
  towards = centre - points
  towards /= np.linalg.norm(towards, axis=1, keepdims=True)
  assert rewards.vector_alignment(points, normals, centre) == pytest.approx(
      np.mean(np.sum(towards * normals, axis=1)), rel=1e-12)
