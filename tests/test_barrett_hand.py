"""Barrett Hand: kinematics, coupling, torque limits, contact zones, grasp hold."""

import numpy as np
import pytest
from dm_control import mjcf

from graspsuite.entities import barrett_constants as consts
from graspsuite.entities.barrett_hand import BarrettHand
from graspsuite.tasks import physics_probes
from tests.conftest import clear_workspace, make_world, step

OPEN = (0, 0, 0, -2, -2, -2)
CLOSE = (0, 0, 0, 2, 2, 2)


@pytest.fixture(scope="module")
def hand_physics():
  hand = BarrettHand()
  physics = mjcf.Physics.from_mjcf_model(hand.mjcf_model)
  physics.forward()
  return hand, physics


def test_total_mass_matches_barrett_datasheet(hand_physics):
  _, physics = hand_physics
  assert physics.model.body_mass.sum() == pytest.approx(0.982, abs=1e-6)
  assert consts.TOTAL_MASS == pytest.approx(0.982, abs=1e-6)


def test_standalone_hand_compiles_joint_ranges_in_radians(hand_physics):
  hand, physics = hand_physics
  np.testing.assert_allclose(physics.bind(hand.proximal_joints).range, [consts.PROXIMAL_RANGE] * 3)
  np.testing.assert_allclose(physics.bind(hand.distal_joints).range, [consts.DISTAL_RANGE] * 3)


def test_open_fingertips_follow_published_link_lengths(hand_physics):
  hand, physics = hand_physics
  tips = physics.bind(hand.fingertip_sites).xpos
  # Open: proximal along the palm plane, distal bent 42 deg towards +z.
  expected_x = consts.KNUCKLE_LENGTH + consts.PROXIMAL_LENGTH + (
      consts.DISTAL_LENGTH * np.cos(consts.DISTAL_BEND)
      - consts.FINGERTIP_OFFSET * np.sin(consts.DISTAL_BEND))
  np.testing.assert_allclose(tips[:, 0], [expected_x, expected_x, -expected_x], atol=1e-9)
  np.testing.assert_allclose(tips[:, 1], [0.025, -0.025, 0.0], atol=1e-9)


def test_hand_exposes_sites_geoms_and_sensors(hand_physics):
  hand, _ = hand_physics
  assert len(hand.hull_sites) == 13  # 3 tips, 3 + 3 joints, 4 palm corners
  assert len(hand.grasp_keypoint_sites) == 4
  assert len(hand.inner_touch_sensors) == 7  # palm + 2 pads per finger
  assert len(hand.outer_touch_sensors) == 6
  assert len(hand.actuators) == 3
  assert not set(hand.inner_geoms) & set(hand.outer_geoms)


def test_torque_drives_proximal_to_limit_and_distal_follows_one_third():
  env, task = make_world("floating")
  physics = env.physics
  clear_workspace(task, physics)
  task.place_hand(physics, (0.4, 0.0), 0.0, height=0.3)
  step(env, CLOSE, 100)  # 2 s
  proximal = physics.bind(task.hand.proximal_joints).qpos
  distal = physics.bind(task.hand.distal_joints).qpos
  np.testing.assert_allclose(proximal, consts.PROXIMAL_RANGE[1], atol=0.02)
  np.testing.assert_allclose(distal, proximal / 3.0, atol=0.02)
  # And -2 N m opens the hand back to the lower limit.
  step(env, OPEN, 100)
  np.testing.assert_allclose(physics.bind(task.hand.proximal_joints).qpos, 0.0, atol=0.02)


def test_finger_torque_commands_are_clipped_to_two_newton_metres(floating_world):
  env, task = floating_world
  env.reset()
  physics = env.physics
  # Bypass the task's own clip: command beyond-limit torques to the actuators.
  task.hand.set_finger_torques(physics, [5.0, -7.0, 2.5])
  np.testing.assert_array_equal(physics.bind(task.hand.actuators).ctrl, [5.0, -7.0, 2.5])
  physics.step()
  np.testing.assert_allclose(physics.bind(task.hand.actuators).force, [2.0, -2.0, 2.0])
  # Through the environment: an out-of-range action is clipped the same way.
  step(env, (0, 0, 0, 9.0, -9.0, 0.5))
  np.testing.assert_allclose(physics.bind(task.hand.actuators).force, [2.0, -2.0, 0.5])


def test_inner_touch_reads_palm_side_and_outer_reads_back_of_finger():
  # A 0.5 kg ball resting on F1's proximal pad (palm facing up) versus on
  # the back of the same link (hand turned over); -2 N m holds the fingers open.
  weight = 0.5 * 9.81
  for palm_up in (True, False):
    hand = BarrettHand()
    arena = mjcf.RootElement()
    arena.compiler.angle = "radian"
    frame = arena.worldbody.attach(hand.mjcf_model)
    frame.pos = (0, 0, 0.3)
    if palm_up:
      ball_pos = (0.085, 0.025, 0.3 + 0.10 + 0.012)
    else:
      frame.quat = (0, 1, 0, 0)  # half a turn about x: the finger backs face up
      ball_pos = (0.085, -0.025, 0.3 - 0.08 + 0.012)
    ball = arena.worldbody.add("body", pos=ball_pos)
    ball.add("freejoint")
    ball.add("geom", type="sphere", size=(0.008,), mass=0.5)
    physics = mjcf.Physics.from_mjcf_model(arena)
    physics.bind(hand.actuators).ctrl = -consts.MAX_FINGER_TORQUE
    for _ in range(300):
      physics.step()
    inner = physics.bind(hand.inner_touch_sensors).sensordata
    outer = physics.bind(hand.outer_touch_sensors).sensordata
    if palm_up:
      assert inner[1] == pytest.approx(weight, rel=0.05)  # F1 proximal pad
      assert outer.sum() == 0.0
    else:
      assert outer[0] == pytest.approx(weight, rel=0.05)  # F1 proximal shell
      assert inner.sum() == 0.0


def test_closed_hand_holds_cube_for_ten_seconds_after_lift():
  env, task = make_world("floating")
  result = physics_probes.lift_and_hold(env, task)  # 1 s closing, 0.2 m lift, 10 s hold
  assert result.lifted_height > 0.2
  assert result.final_height > result.lifted_height - 0.01
  assert result.drift < 0.01
  # Every inner pad of a closed power grasp: the palm presses the cube.
  assert result.palm_force > 1.0


def test_breakaway_lets_distal_keep_closing_when_proximal_is_blocked():
  results = {}
  for breakaway in (False, True):
    env, task = make_world("floating", breakaway=breakaway)
    physics = env.physics
    task.place_prop(physics, (0.6, 0.0), 0.0)
    task.place_hand(physics, (0.6 - 0.035 - 0.004, 0.0), 0.0)
    physics.forward()
    step(env, CLOSE, 75)
    inner = physics.bind(task.hand.inner_touch_sensors).sensordata
    outer = physics.bind(task.hand.outer_touch_sensors).sensordata
    proximal_touch = inner[1::2] + outer[0::2]  # proximal pad + shell per finger
    results[breakaway] = (physics.bind(task.hand.proximal_joints).qpos.copy(),
                          physics.bind(task.hand.distal_joints).qpos.copy(),
                          proximal_touch > 0)
  prox_coupled, dist_coupled, _ = results[False]
  prox_free, dist_free, blocked = results[True]
  np.testing.assert_allclose(dist_coupled, prox_coupled / 3, atol=0.02)
  # The clutch slips only on fingers whose proximal link is blocked by the
  # cube; a slipped finger's distal link closes beyond 1/3 of the proximal
  # angle until it too meets the cube. Fingers not blocked stay coupled.
  assert blocked.sum() >= 2
  beyond = dist_free - prox_free / 3
  assert np.max(beyond[blocked]) > 0.15
  np.testing.assert_allclose(beyond[~blocked], 0.0, atol=0.02)


def test_palm_velocity_sensors_read_the_commanded_hand_motion_in_the_world_frame():
  # The hand drives along +y at 0.3 m/s while it turns at 0.5 rad/s.
  env, task = make_world("floating")
  physics = env.physics
  clear_workspace(task, physics)
  linear, angular = task.hand.palm_velocity_sensors
  step(env, (0.0, 0.3, 0.5, -2, -2, -2), 25)
  v = physics.bind(linear).sensordata.copy()
  w = physics.bind(angular).sensordata.copy()
  np.testing.assert_allclose(w, [0.0, 0.0, 0.5], atol=0.03)
  # The command is in the hand's yaw frame: its planar speed, whatever the heading.
  assert np.hypot(v[0], v[1]) == pytest.approx(0.3, abs=0.03) and abs(v[2]) < 0.02
  # The same numbers as the palm's position differentiated over one substep.
  site = physics.bind(task.hand.palm_site)
  before = site.xpos.copy()
  physics.step()
  np.testing.assert_allclose((site.xpos - before) / physics.timestep(), v, atol=0.01)
