"""Each reward term on constructed states with known answers."""

import numpy as np
import pytest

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
