"""Initial states: random placement and the paper's two special states.

* random: the object stands anywhere in the task's ``object_workspace``
  (default :data:`OBJECT_WORKSPACE`) with a random yaw; the hand waits at home
  with its fingers open.
* close_finger ("potential collision"): the fingers are closed and the object
  stands just in front of them, so opening them would hit it unless the hand
  moves back first.
* shallow ("unreliable grasp points"): the fingers are half closed with the
  object between the fingertips, far from the palm.

Every state is physically valid: after placing, no robot geom touches the
object (the object is moved away in 3 mm steps until none does).
"""

from __future__ import annotations

import numpy as np
from dm_control import composer

# The object's workspace: every position is graspable by the arm from the home
# pose (tests/test_tasks.py checks the grasp poses are reachable).
OBJECT_WORKSPACE_X = (0.50, 0.68)
OBJECT_WORKSPACE_Y = (-0.18, 0.18)
OBJECT_WORKSPACE = (OBJECT_WORKSPACE_X, OBJECT_WORKSPACE_Y)
OBJECT_YAW_RANGE = (-np.pi / 4, np.pi / 4)
# Where the hand starts in random placements: 14 cm or more from any object.
HOME_PALM_XY = (0.36, 0.0)
HOME_YAW = 0.0
# Special states: hand poses, finger angles, gaps.
SPECIAL_PALM_X = (0.40, 0.55)
SPECIAL_PALM_Y = (-0.12, 0.12)
SPECIAL_YAW = (-0.4, 0.4)
CLOSED_FINGER_RANGE = (1.7, 2.1)  # rad: fingers curled in front of the palm
CLOSE_FINGER_GAP = (0.003, 0.015)  # m between the fingers' front and the object
LATERAL_OFFSET = 0.015  # m, object offset across the palm
SHALLOW_TIP_CLEARANCE = 0.003  # m between each fingertip and the object's side
_CLEARANCE_STEP = 0.003  # m
_MAX_CLEARANCE_STEPS = 15


def place_random(task, physics, random_state):
  task.hand.set_finger_angles(physics, np.zeros(3))
  task.place_hand(physics, HOME_PALM_XY, HOME_YAW)
  x_range, y_range = task.object_workspace
  task.place_prop(physics, (random_state.uniform(*x_range), random_state.uniform(*y_range)),
                  random_state.uniform(*OBJECT_YAW_RANGE))


def _random_hand_pose(task, physics, random_state):
  xy = np.array([random_state.uniform(*SPECIAL_PALM_X), random_state.uniform(*SPECIAL_PALM_Y)])
  yaw = random_state.uniform(*SPECIAL_YAW)
  task.place_hand(physics, xy, yaw)
  normal = np.array([np.cos(yaw), np.sin(yaw)])
  lateral = np.array([-np.sin(yaw), np.cos(yaw)])
  return xy, yaw, normal, lateral


def _depth_of_sites(physics, sites, palm_xy, normal):
  return (physics.bind(sites).xpos[:, :2] - palm_xy) @ normal


def _place_clear_of_robot(task, physics, xy, yaw, normal):
  """Places the prop at ``xy`` or, if it would touch the robot, further along ``normal``."""
  for _ in range(_MAX_CLEARANCE_STEPS):
    task.place_prop(physics, xy, yaw)
    physics.forward()
    if task.prop_robot_contacts(physics) == 0:
      return
    xy = xy + _CLEARANCE_STEP * normal
  raise composer.EpisodeInitializationError("no collision-free placement of the object")


def place_close_finger(task, physics, random_state):
  task.hand.set_finger_angles(physics, np.full(3, random_state.uniform(*CLOSED_FINGER_RANGE)))
  palm_xy, yaw, normal, lateral = _random_hand_pose(task, physics, random_state)
  physics.forward()
  # The fingers' front: the farthest hull point along the palm normal.
  front = _depth_of_sites(physics, task.hand.hull_sites, palm_xy, normal).max()
  depth = front + task.object_half_extents[0] + random_state.uniform(*CLOSE_FINGER_GAP)
  offset = random_state.uniform(-LATERAL_OFFSET, LATERAL_OFFSET)
  _place_clear_of_robot(task, physics, palm_xy + depth * normal + offset * lateral, yaw, normal)


def shallow_finger_angle(task, physics, separation):
  """Proximal angle at which F1's and F3's tips are ``separation`` apart (bisection)."""
  low, high = 0.3, 2.3
  for _ in range(20):
    middle = 0.5 * (low + high)
    task.hand.set_finger_angles(physics, np.full(3, middle))
    physics.forward()
    tips = physics.bind(task.hand.fingertip_sites).xpos
    if np.linalg.norm(tips[0, :2] - tips[2, :2]) > separation:
      low = middle
    else:
      high = middle
  return low


def place_shallow(task, physics, random_state):
  palm_xy, yaw, normal, lateral = _random_hand_pose(task, physics, random_state)
  width = 2 * task.object_half_extents[1]  # across the palm (prop turned with the hand)
  angle = shallow_finger_angle(task, physics, width + 2 * SHALLOW_TIP_CLEARANCE)
  task.hand.set_finger_angles(physics, np.full(3, angle))
  physics.forward()
  tip_depth = _depth_of_sites(physics, task.hand.fingertip_sites, palm_xy, normal).mean()
  # The tips reach the object's sides between its middle and its near face.
  depth = tip_depth + random_state.uniform(0.0, 0.5) * task.object_half_extents[0]
  tips_xy = physics.bind(task.hand.fingertip_sites).xpos[:, :2]
  centre_lateral = float(((tips_xy[0] + tips_xy[2]) / 2 - palm_xy) @ lateral)
  _place_clear_of_robot(task, physics, palm_xy + depth * normal + centre_lateral * lateral, yaw,
                        normal)


PLACERS = {"random": place_random, "close_finger": place_close_finger, "shallow": place_shallow}
