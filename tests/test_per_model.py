"""Per-model lookups: built once per compiled model, rebuilt for a new one."""

import numpy as np
from dm_control import mjcf

from graspsuite.per_model import PerModel
from tests.conftest import clear_workspace, make_world


def _physics():
  root = mjcf.RootElement()
  root.worldbody.add("geom", type="sphere", size=[0.1])
  return mjcf.Physics.from_mjcf_model(root)


def test_value_is_built_once_per_compiled_model():
  calls = []
  lookup = PerModel(lambda physics: calls.append(physics) or len(calls))
  first, second = _physics(), _physics()
  assert [lookup(first), lookup(first), lookup(first)] == [1, 1, 1]
  assert lookup(second) == 2  # a different compiled model: rebuilt
  assert lookup(second) == 2
  assert lookup(first) == 3  # and back
  assert len(calls) == 3


def test_arm_joint_at_its_limit_is_reported_from_the_joint_position():
  env, task = make_world("arm")
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, (0.5, 0.0), 0.0)
  assert not task.joint_limit_reached(physics)
  joint = physics.bind(task.mount.joints[5])
  low, high = task.mount.joint_limits[5]
  for value, reached in ((low + 0.02, False), (low + 0.005, True), (high - 0.02, False),
                         (high - 0.005, True)):
    joint.qpos = value
    assert task.joint_limit_reached(physics) is reached, value
  assert np.isfinite(physics.data.qpos).all()
