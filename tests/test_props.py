"""Props: catalogue, key points in the world, and the documented push response."""

import numpy as np
import pytest

from graspsuite.entities import props
from graspsuite.tasks import physics_probes, scenarios
from tests.conftest import make_world


def test_catalogue_matches_ycb_masses_and_sizes():
  expected = {  # kg, bounding box mm (FACTS.md, Calli et al. 2015)
      "cylinder": (0.414, (102, 102, 140)),
      "can": (0.349, (68, 68, 102)),
      "mustard_bottle": (0.603, (58, 96, 191)),
      "wood_block": (0.729, (89, 90, 206)),
  }
  for name, (mass, size_mm) in expected.items():
    prop = props.make_prop(name)
    assert prop.mass == pytest.approx(mass)
    np.testing.assert_allclose(2000 * prop.half_extents, size_mm, atol=0.5)


def test_unknown_prop_names_the_valid_ones():
  with pytest.raises(ValueError, match="cube, cylinder, can, mustard_bottle, wood_block"):
    props.make_prop("teapot")


def test_prop_key_points_follow_its_pose():
  env, task = make_world("floating", prop="wood_block")
  physics = env.physics
  task.place_prop(physics, (0.55, 0.1), np.pi / 2)
  physics.forward()
  points = task.prop.key_points(physics)
  # Turned a quarter about z: the 89 mm side now spans world y, 90 mm world x.
  np.testing.assert_allclose(points.min(axis=0), [0.55 - 0.045, 0.1 - 0.0445, 0.0], atol=1e-6)
  np.testing.assert_allclose(points.max(axis=0), [0.55 + 0.045, 0.1 + 0.0445, 0.206], atol=1e-6)
  centre, _, half = task.prop.bounding_box(physics)
  np.testing.assert_allclose(centre, [0.55, 0.1, 0.103], atol=1e-6)
  np.testing.assert_allclose(half, [0.0445, 0.045, 0.103])


# The dynamic rows' pushes, and the dynamic re-grasp's move-out push (7 N:
# about 0.18 m, out of the open hand).
@pytest.mark.parametrize("force, documented", [(5.0, 0.025), (8.0, 0.296),
                                               (scenarios.MOVE_OUT_FORCE, 0.18)])
def test_push_for_0_3_s_slides_cube_as_documented(force, documented):
  env, task = make_world("floating")
  result = physics_probes.push_cube(env, task, force)
  estimate, speed = props.push_slide_estimate(force, 0.3, props.CUBE.mass)
  assert result.slid == pytest.approx(estimate, rel=0.3)
  assert result.slid == pytest.approx(documented, rel=0.1)
  assert result.peak_speed == pytest.approx(speed, rel=0.1)
  assert result.final_speed < 1e-3


def test_the_cube_is_seven_centimetres_of_aluminium():
  cube = props.make_prop("cube")
  assert cube.mass == pytest.approx(2700.0 * 0.07 ** 3, abs=1e-3)  # 0.926 kg
  np.testing.assert_allclose(cube.half_extents, [0.035] * 3)
  # Its floor friction (4.5 N) holds it against a 4 N push and gives way to 5 N.
  assert props.PROP_FRICTION[0] * props.CUBE.mass * props.GRAVITY == pytest.approx(4.54, abs=0.01)
  env, task = make_world("floating")
  assert physics_probes.push_cube(env, task, 4.0).slid < 1e-3
