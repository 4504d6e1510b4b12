"""The noisy, partial view of the object key points."""

import numpy as np
import pytest

from graspsuite import geometry
from graspsuite.tasks import perception

BOX = geometry.box_key_points(np.array([0.6, 0.0, 0.035]), np.eye(3), np.full(3, 0.035))


def test_noise_has_the_paper_standard_deviation():
  rng = np.random.RandomState(0)
  settings = perception.PerceptionSettings(partial_view=False)
  errors = np.concatenate([perception.observe_key_points(BOX, np.zeros(3), settings, rng)[0] - BOX
                           for _ in range(400)])
  assert errors.std() == pytest.approx(0.02, rel=0.1)
  assert abs(errors.mean()) < 0.002


def test_partial_view_holds_the_13_points_facing_the_hand():
  rng = np.random.RandomState(0)
  observed, indices = perception.observe_key_points(BOX, np.array([0.3, 0.0, 0.035]),
                                                    perception.PerceptionSettings(), rng)
  assert observed.shape == (13, 3) and len(set(indices)) == 13
  # Seen from -x: all 9 points of the near face and 4 of the middle layer.
  near_x = BOX[indices][:, 0]
  assert np.sum(np.isclose(near_x, 0.565)) == 9
  assert np.all(near_x <= 0.6 + 1e-9)


def test_complete_view_is_exact_and_unbiased():
  rng = np.random.RandomState(0)
  observed, indices = perception.observe_key_points(BOX, np.zeros(3), perception.COMPLETE_VIEW, rng)
  np.testing.assert_array_equal(indices, np.arange(27))
  np.testing.assert_array_equal(observed, BOX)
  np.testing.assert_allclose(observed.mean(axis=0), [0.6, 0.0, 0.035])


def test_bad_settings_raise():
  with pytest.raises(ValueError, match="noise_std"):
    perception.PerceptionSettings(noise_std=-1)
  with pytest.raises(ValueError, match="num_visible"):
    perception.PerceptionSettings(num_visible=30)


def test_visible_indices_match_a_numpy_stable_sort_on_turned_boxes():
  rng = np.random.default_rng(0)
  for _ in range(300):
    rotation = geometry.yaw_rotation(rng.uniform(-np.pi, np.pi))
    points = geometry.box_key_points(np.array([0.6, 0.0, 0.035]), rotation, np.full(3, 0.035))
    viewpoint = np.array([0.36, rng.uniform(-0.2, 0.2), 0.045])
    centre = points.mean(axis=0)
    direction = (centre - viewpoint) / np.linalg.norm(centre - viewpoint)
    expected = np.sort(np.argsort((points - centre) @ direction, kind="stable")[:13])
    np.testing.assert_array_equal(perception.visible_indices(points, viewpoint, 13), expected)


def test_centre_in_hand_frame_matches_numpy_bit_for_bit():
  rng = np.random.default_rng(0)
  for _ in range(500):
    points = rng.normal(size=(rng.integers(1, 28), 3)) * 0.3 + 0.5
    palm, yaw = rng.normal(size=3), rng.uniform(-4.0, 4.0)
    dx, dy, dz = points.mean(axis=0) - palm
    c, s = np.cos(yaw), np.sin(yaw)
    expected = np.array([c * dx + s * dy, -s * dx + c * dy, dz])
    np.testing.assert_array_equal(perception.centre_in_hand_frame(points, palm, yaw), expected)
