"""Low-level loop: hand velocity tracking, IK accuracy, limits and flags."""

import itertools

import mujoco
import numpy as np
import pytest

from graspsuite.control import inverse_kinematics
from graspsuite.tasks import grasp_world
from tests.conftest import clear_workspace, make_world

HEIGHT = grasp_world.HAND_HEIGHT


def _run(env, task, start, yaw, action, steps):
  """Moves the hand from ``start``; returns displacement, turn and worst errors."""
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, start, yaw)
  physics.forward()
  palm = physics.bind(task.hand.palm_site)
  origin = palm.xpos.copy()
  normal = palm.xmat.reshape(3, 3)[:, 2].copy()
  heading0 = np.arctan2(normal[1], normal[0])
  height_drift = tilt = tracking = 0.0
  for _ in range(steps):
    env.step(np.asarray(action, dtype=float))
    normal = palm.xmat.reshape(3, 3)[:, 2]
    height_drift = max(height_drift, abs(palm.xpos[2] - HEIGHT))
    tilt = max(tilt, np.degrees(np.arcsin(abs(normal[2]))))
    tracking = max(tracking, np.linalg.norm(palm.xpos - task.controller.target_position))
  turn = np.angle(np.exp(1j * (np.arctan2(normal[1], normal[0]) - heading0)))
  return palm.xpos - origin, turn, height_drift, tilt, tracking


@pytest.mark.parametrize("mount", ["arm", "floating"])
def test_half_metre_per_second_for_one_second_moves_palm_half_a_metre(mount):
  env, task = make_world(mount)
  moved, turn, drift, tilt, _ = _run(env, task, (0.32, 0.0), 0.0, (0.5, 0, 0, 0, 0, 0), 50)
  assert moved[0] == pytest.approx(0.5, rel=0.1)
  assert abs(moved[1]) < 0.005 and abs(turn) < 0.01
  assert drift < 0.005
  assert tilt < 2.0
  moved, _, drift, tilt, _ = _run(env, task, (0.5, -0.25), 0.0, (0, 0.5, 0, 0, 0, 0), 50)
  assert moved[1] == pytest.approx(0.5, rel=0.1)
  assert drift < 0.005 and tilt < 2.0


@pytest.mark.parametrize("mount", ["arm", "floating"])
def test_one_radian_per_second_for_one_second_turns_one_radian(mount):
  env, task = make_world(mount)
  moved, turn, drift, tilt, _ = _run(env, task, (0.5, 0.0), -0.5, (0, 0, 1.0, 0, 0, 0), 50)
  assert turn == pytest.approx(1.0, rel=0.1)
  assert np.linalg.norm(moved[:2]) < 0.005
  assert drift < 0.005 and tilt < 2.0


def test_ik_reaches_every_palm_pose_of_the_workspace_within_a_millimetre(arm_world):
  env, task = arm_world
  physics = env.physics
  clear_workspace(task, physics)
  grid = itertools.product(np.linspace(*grasp_world.PALM_WORKSPACE_X, 5),
                           np.linspace(*grasp_world.PALM_WORKSPACE_Y, 5),
                           np.linspace(*grasp_world.PALM_WORKSPACE_YAW, 5))
  for x, y, yaw in grid:
    result = task.place_hand(physics, (x, y), yaw)
    assert result.reached and not result.limit_reached, (x, y, yaw)
    assert result.position_error < 1e-3 and result.rotation_error < 1e-3
    physics.forward()
    assert not task.self_collision(physics), (x, y, yaw)
    np.testing.assert_allclose(physics.bind(task.hand.palm_site).xpos, (x, y, HEIGHT), atol=1e-3)


def test_dynamic_tracking_error_stays_under_5_mm_across_the_workspace(arm_world):
  env, task = arm_world
  worst = 0.0
  # A lawnmower sweep at 0.5 m/s over the workspace, turning as it goes.
  for y_start, vy in ((-0.28, 0.5), (0.28, -0.5)):
    for x in (0.36, 0.5, 0.64):
      _, _, drift, tilt, tracking = _run(env, task, (x, y_start), 0.0, (0, vy, 0.5 * vy, 0, 0, 0), 55)
      worst = max(worst, tracking)
      assert drift < 0.005 and tilt < 2.0
  assert worst < 0.005


def test_target_beyond_reach_is_flagged_and_never_raises(arm_world):
  env, task = arm_world
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, (0.6, 0.0), 0.0)
  flagged = 0
  for _ in range(75):  # 1.5 s at 0.5 m/s would end at x = 1.35 m
    env.step(np.array([0.5, 0, 0, 0, 0, 0]))
    flagged += task.target_unreachable()
  palm_x = physics.bind(task.hand.palm_site).xpos[0]
  assert flagged > 10
  assert 0.75 < palm_x < 0.86  # stopped at the edge of the reach (0.855 m)
  # And it comes back when commanded.
  env.step(np.array([-0.5, 0, 0, 0, 0, 0]))
  assert not task.target_unreachable()


def test_driving_into_the_folded_elbow_raises_the_joint_limit_flag(arm_world):
  env, task = arm_world
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, (0.4, 0.0), 0.0)
  assert not task.joint_limit_reached(physics)
  for _ in range(25):  # towards x = 0.15: the elbow folds to its limit
    env.step(np.array([-0.5, 0, 0, 0, 0, 0]))
  assert task.joint_limit_reached(physics)
  q4 = physics.bind(task.mount.joints[3]).qpos[0]
  assert q4 >= task.mount.joint_limits[3, 0] - 0.01  # held at, not through, the limit


def test_self_collision_is_detected(arm_world):
  env, task = arm_world
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, (0.5, 0.0), 0.0)
  physics.forward()
  assert not task.self_collision(physics)
  # Joint 2 forward and the elbow folded onto the shoulder.
  physics.bind(task.mount.joints).qpos = [-1.97, 1.66, 0.09, -2.72, 0.72, 2.91, 0.65]
  physics.forward()
  assert task.self_collision(physics)


def test_standalone_arm_compiles_franka_joint_limits_in_radians():
  from dm_control import mjcf  # pylint: disable=import-outside-toplevel
  from graspsuite.entities.panda_arm import PandaArm  # pylint: disable=import-outside-toplevel
  arm = PandaArm()
  physics = mjcf.Physics.from_mjcf_model(arm.mjcf_model)
  np.testing.assert_allclose(physics.bind(arm.joints).range, arm.joint_limits)
  ids = physics.bind(arm.joints).element_id
  np.testing.assert_allclose(physics.model.jnt_actfrcrange[ids, 1], [87, 87, 87, 87, 12, 12, 12])


def test_arm_joint_torques_saturate_at_franka_limits(arm_world):
  env, task = arm_world
  env.reset()
  physics = env.physics
  # A set-point 1 rad away on every joint asks for far more than the limits.
  joints = physics.bind(task.mount.joints)
  servos = physics.bind(task.mount.position_actuators)
  # The servo set-point is the actuator's activation.
  physics.data.act[physics.model.actuator_actadr[servos.element_id]] = joints.qpos + 1.0
  servos.ctrl = 0.0
  physics.bind(task.mount.velocity_actuators).ctrl = 0.0
  physics.step()
  np.testing.assert_allclose(np.abs(joints.qfrc_actuator), [87, 87, 87, 87, 12, 12, 12], rtol=1e-6)


def test_floating_mount_has_no_self_collision_and_no_arm_limits(floating_world):
  env, task = floating_world
  env.reset()
  assert not task.self_collision(env.physics)
  assert not task.joint_limit_reached(env.physics)


def test_rotation_error_is_the_axis_angle_of_the_relative_rotation():
  rng = np.random.default_rng(0)
  for _ in range(200):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.0, np.pi - 1e-3)
    current = np.empty(9)
    mujoco.mju_quat2Mat(current, _random_quaternion(rng))
    current = current.reshape(3, 3)
    turn = np.empty(9)
    mujoco.mju_quat2Mat(turn, np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis]))
    target = turn.reshape(3, 3) @ current
    np.testing.assert_allclose(inverse_kinematics._rotation_error(current, target),  # pylint: disable=protected-access
                               angle * axis, atol=1e-9)


def _random_quaternion(rng):
  quaternion = rng.normal(size=4)
  return quaternion / np.linalg.norm(quaternion)



@pytest.mark.parametrize("mount", ["floating", "arm"])
def test_many_hands_in_one_call_command_as_each_controller_does(mount):
  # Two sets of the same worlds: one commanded controller by controller, one
  # through the batch; speeds past the bounds and targets out of reach included.
  from graspsuite.control.motion_batch import MotionBatch  # pylint: disable=import-outside-toplevel
  own, batched = [make_world(mount) for _ in range(3)], [make_world(mount) for _ in range(3)]
  physics = [env.physics for env, _ in batched]
  batch = MotionBatch([task.controller for _, task in batched], physics,
                      batched[0][1].hand.finger_actuator_ids(physics[0]))
  rng = np.random.default_rng(0)
  flags = np.zeros(3)
  for t in range(300):
    commands = rng.uniform(-1.5, 1.5, size=(3, 4))
    commands[:, :2] += 1.2 if t < 150 else -1.2  # drives every hand to the edge of its reach
    torques = rng.uniform(-2.0, 2.0, size=(3, 3))
    for (env, task), command, torque in zip(own, commands, torques):
      task.controller.command(env.physics, *command[:3], vz=command[3])
      task.hand.set_finger_torques(env.physics, torque)
    batch.command(commands, torques)
    for (env_a, task_a), (env_b, task_b) in zip(own, batched):
      np.testing.assert_array_equal(env_a.physics.data.act, env_b.physics.data.act)
      np.testing.assert_array_equal(env_a.physics.data.ctrl, env_b.physics.data.ctrl)
      np.testing.assert_array_equal(task_a.controller.joint_target, task_b.controller.joint_target)
      np.testing.assert_array_equal(task_a.controller.target_position,
                                    task_b.controller.target_position)
      status = task_b.controller.status
      assert task_a.controller.status == status
      flags += (status.joint_limit_reached, status.speed_limited, status.target_unreachable)
  assert flags[2] > 30  # the edge of the reach held the hands back, and
  if mount == "arm":  # the arm's joints at their speed and position limits
    assert flags[1] > 30 and flags[0] > 0
  with pytest.raises(ValueError, match=r"commands \(3, 4\)"):
    batch.command(np.zeros((2, 4)), np.zeros((3, 3)))
  other = make_world("arm" if mount == "floating" else "floating")[1]
  with pytest.raises(ValueError, match="all be on floating mounts or all on arms"):
    MotionBatch([batched[0][1].controller, other.controller], physics[:1] + [physics[0]],
                batched[0][1].hand.finger_actuator_ids(physics[0]))


def test_a_floating_yaw_stop_holds_the_hand_there_and_lets_it_turn_back():
  from graspsuite.entities.floating_mount import WRIST_YAW_RANGE  # pylint: disable=import-outside-toplevel
  stopped_env, stopped = make_world("floating", floating_yaw_range=WRIST_YAW_RANGE)
  free_env, free = make_world("floating")
  # Four seconds at the full yaw rate from the home heading.
  _, turn, _, _, _ = _run(free_env, free, (0.5, 0.0), 0.0, (0, 0, 1.0, 0, 0, 0), 200)
  assert abs(turn) == pytest.approx(np.pi - (4.0 - np.pi), abs=0.1)  # 4 rad, wrapped
  _, turn, drift, tilt, _ = _run(stopped_env, stopped, (0.5, 0.0), 0.0, (0, 0, 1.0, 0, 0, 0), 200)
  assert turn == pytest.approx(WRIST_YAW_RANGE[1], abs=0.02)
  assert stopped.controller.joint_limit_held and stopped.controller.target_yaw == WRIST_YAW_RANGE[1]
  assert drift < 0.005 and tilt < 2.0
  # No wind-up past the stop: turning back at once turns it back.
  physics = stopped_env.physics
  yaw = physics.bind(stopped.mount.joints[3]).qpos[0]
  for _ in range(25):
    stopped_env.step(np.array([0, 0, -1.0, 0, 0, 0]))
  assert physics.bind(stopped.mount.joints[3]).qpos[0] == pytest.approx(yaw - 0.5, abs=0.05)
  assert not stopped.controller.joint_limit_held


@pytest.mark.parametrize("kwargs, message", [
    ({"mount": "floating", "floating_yaw_range": (0.5, 2.5)}, "around the home heading"),
    ({"mount": "arm", "floating_yaw_range": (-2.5, 2.5)}, "floating mount's yaw stop"),
])
def test_bad_floating_yaw_ranges_are_refused(kwargs, message):
  with pytest.raises(ValueError, match=message):
    grasp_world.GraspWorld(**kwargs)


def test_many_floating_hands_with_yaw_stops_command_as_each_controller_does():
  from graspsuite.control.motion_batch import MotionBatch  # pylint: disable=import-outside-toplevel
  worlds = [make_world("floating", floating_yaw_range=(-1.0, 1.0)) for _ in range(4)]
  own, batched = worlds[:2], worlds[2:]
  physics = [env.physics for env, _ in batched]
  batch = MotionBatch([task.controller for _, task in batched], physics,
                      batched[0][1].hand.finger_actuator_ids(physics[0]))
  held = 0
  for t in range(150):
    commands = np.array([[0.0, 0.0, 1.0 if t < 100 else -1.0, 0.0], [0.0, 0.0, -1.0, 0.0]])
    for (env, task), command in zip(own, commands):
      task.controller.command(env.physics, *command[:3], vz=command[3])
    batch.command(commands, np.zeros((2, 3)))
    for (env_a, task_a), (env_b, task_b) in zip(own, batched):
      np.testing.assert_array_equal(env_a.physics.data.act, env_b.physics.data.act)
      np.testing.assert_array_equal(env_a.physics.data.ctrl, env_b.physics.data.ctrl)
      assert task_a.controller.status == task_b.controller.status
      held += task_b.controller.joint_limit_held
  assert held > 100  # both hands sat at their stops
