"""The physical world every grasping task shares, as a composer Task base.

Composes the arena, a mount (Panda arm or floating carriage), the Barrett Hand
and one prop; owns the action interface of the paper:

    action = (v_x, v_y, yaw rate, tau_F1, tau_F2, tau_F3)

with |v| <= 1 m/s, |yaw rate| <= 1 rad/s and |tau| <= 2 N m, at 50 Hz over
2 ms physics steps. Scoring lives in the subclasses.
"""

from __future__ import annotations

import collections

import numpy as np
from dm_control import composer
from dm_env import specs

from graspsuite.control.hand_motion import (MAX_HAND_SPEED, MAX_YAW_RATE, HandMotionController)
from graspsuite.entities import barrett_constants
from graspsuite.entities.arena import GraspArena
from graspsuite.entities.barrett_hand import BarrettHand
from graspsuite.entities.floating_mount import FloatingMount
from graspsuite.entities.panda_arm import PandaArm
from graspsuite.entities.props import Prop, make_prop
from graspsuite.per_model import PerModel
from graspsuite.tasks.contacts import geom_mask
from graspsuite.tasks.robot_safety import JOINT_LIMIT_MARGIN, safety_flags

CONTROL_TIMESTEP = 0.02  # 50 Hz high-level loop (paper)
PHYSICS_TIMESTEP = 0.002  # 500 Hz low-level loop (paper)

# Palm-centre height above the ground: the lowest height at which the palm
# and the lower finger F2 clear the ground by 1 cm (palm half height 35 mm);
# it puts the closing plane 1 cm above the 7 cm cube's centre.
HAND_HEIGHT = 0.045

# Arm base at the world origin facing +x; the home palm pose in front of it.
HOME_PALM_POSITION = (0.45, 0.0, HAND_HEIGHT)
HOME_YAW = 0.0
# Elbow-up, flange-down posture with the palm at (0.6, 0, HAND_HEIGHT) facing
# +x; the IK's redundancy resolution pulls towards it.
PANDA_HOME_QPOS = (0.0, 0.635, 0.0, -2.13, 0.0, 2.764, 0.0)

# Where the arm can put the palm at HAND_HEIGHT, facing any yaw in
# [-pi/2, pi/2], without a joint at its limit (tests/test_hand_motion.py
# sweeps it): x from 0.32 m (elbow fully folded) to 0.70 m (near full reach).
PALM_WORKSPACE_X = (0.32, 0.70)
PALM_WORKSPACE_Y = (-0.30, 0.30)
PALM_WORKSPACE_YAW = (-np.pi / 2, np.pi / 2)

MOUNTS = ("arm", "floating")

# Action layout.
ACTION_NAMES = ("hand_vx", "hand_vy", "hand_yaw_rate", "tau_f1", "tau_f2", "tau_f3")
ACTION_MINIMUM = np.array([-MAX_HAND_SPEED, -MAX_HAND_SPEED, -MAX_YAW_RATE]
                          + [-barrett_constants.MAX_FINGER_TORQUE] * 3)
ACTION_MAXIMUM = -ACTION_MINIMUM


def clip_actions(actions, shape):
  """``actions`` (of ``shape``: one action, or one per world) as floats clipped
  to the action bounds; a ValueError, showing them, if their shape differs or
  a value is not finite."""
  actions = np.asarray(actions, dtype=float)
  if actions.shape != tuple(shape) or not np.isfinite(actions).all():
    raise ValueError(f"action must be {len(ACTION_NAMES)} finite numbers "
                     f"({', '.join(ACTION_NAMES)}), got {actions!r}")
  return np.minimum(np.maximum(actions, ACTION_MINIMUM), ACTION_MAXIMUM)


class GraspWorld(composer.Task):
  """Arena + mount + Barrett Hand + prop, driven by the paper's actions.

  Args:
    mount: "arm" (Franka Panda with differential IK) or "floating".
    prop: a prop name of :func:`graspsuite.entities.props.make_prop` or a
      :class:`~graspsuite.entities.props.Prop` instance.
    ycb_root: folder with the user's YCB meshes (optional).
    breakaway: enable the Barrett TorqueSwitch model.
    hand_height: palm-centre height of the planar hand motion, m.
    privileged_observables: enable the true hand and prop state (palm
      position, hand yaw, finger angles, prop position and velocity), for
      scripted controllers and debugging.
    floating_yaw_range: the floating mount's yaw stop, (low, high) rad from
      the home heading, e.g. ``(-2.5, 2.5)``, the Panda wrist's
      (:data:`~graspsuite.entities.floating_mount.WRIST_YAW_RANGE`); None
      (default): the floating hand turns without end. Floating mount only.
  """

  def __init__(self, mount: str = "arm", prop="cube", ycb_root=None, breakaway: bool = False,
               hand_height: float = HAND_HEIGHT, control_timestep: float = CONTROL_TIMESTEP,
               physics_timestep: float = PHYSICS_TIMESTEP, privileged_observables: bool = False,
               floating_yaw_range=None):
    if mount not in MOUNTS:
      raise ValueError(f"unknown mount {mount!r}; valid mounts: {', '.join(MOUNTS)}")
    if floating_yaw_range is not None and mount != "floating":
      raise ValueError("floating_yaw_range is the floating mount's yaw stop; the arm's wrist "
                       "has its own (mount='floating' to set it)")
    self._arena = GraspArena()
    self._hand = BarrettHand(breakaway=breakaway)
    self._mount_kind = mount
    self._mount = PandaArm() if mount == "arm" else FloatingMount(yaw_range=floating_yaw_range)
    self._mount.attach(self._hand, attach_site=self._mount.attachment_site)
    self._arena.attach(self._mount)
    self._prop = prop if isinstance(prop, Prop) else make_prop(prop, ycb_root=ycb_root)
    self._arena.add_free_entity(self._prop)
    self._hand_height = float(hand_height)
    # The object's lengths against its prop's (a task may vary its size per
    # episode: graspsuite.tasks.randomization); placements stand it by them.
    self.object_scale = 1.0
    self.set_timesteps(control_timestep=control_timestep, physics_timestep=physics_timestep)
    self._controller = HandMotionController(
        self._mount, self._hand.palm_site, control_timestep,
        home_qpos=PANDA_HOME_QPOS if mount == "arm" else None)
    self._action_spec = specs.BoundedArray(
        shape=(6,), dtype=np.float64, minimum=ACTION_MINIMUM, maximum=ACTION_MAXIMUM,
        name="\t".join(ACTION_NAMES))
    # Stable names whatever the mount: the entities' own observables carry
    # the mount's name in their keys ("panda/barrett_hand/...").
    hand_obs, prop_obs = self._hand.observables, self._prop.observables
    self._task_observables = collections.OrderedDict([
        ("privileged/palm_position", hand_obs.palm_pos),
        ("privileged/hand_yaw", hand_obs.hand_yaw),
        ("privileged/finger_angles", hand_obs.proximal_joint_pos),
        ("privileged/inner_contact_forces", hand_obs.inner_contact_forces),
        ("privileged/object_position", prop_obs.position),
        ("privileged/object_velocity", prop_obs.linear_velocity),
    ])
    for observable_ in self._task_observables.values():
      observable_.enabled = bool(privileged_observables)
    # Vertical hand speed used by the lift test (m/s); 0 keeps the height.
    self.lift_velocity = 0.0
    self._safety_constants = PerModel(self._lookup_safety_constants)

  # Accessors.

  @property
  def task_observables(self):
    return self._task_observables

  @property
  def root_entity(self):
    return self._arena

  @property
  def arena(self):
    return self._arena

  @property
  def hand(self):
    return self._hand

  @property
  def mount(self):
    return self._mount

  @property
  def mount_kind(self):
    return self._mount_kind

  @property
  def prop(self):
    return self._prop

  @property
  def controller(self):
    return self._controller

  @property
  def hand_height(self):
    return self._hand_height

  # Composer methods.

  def action_spec(self, physics):
    del physics  # Unused.
    return self._action_spec

  def initialize_episode(self, physics, random_state):
    self.lift_velocity = 0.0
    self._hand.reset_coupling(physics)
    self._hand.set_finger_angles(physics, np.zeros(3))
    self.place_hand(physics, HOME_PALM_POSITION[:2], HOME_YAW)
    self.place_prop(physics, (0.65, 0.0), 0.0)

  def before_step(self, physics, action, random_state):
    del random_state  # Unused.
    action = clip_actions(action, ACTION_MINIMUM.shape)
    vx, vy, yaw_rate = action[:3].tolist()
    self._controller.command(physics, vx, vy, yaw_rate, vz=self.lift_velocity)
    self._hand.set_finger_torques(physics, action[3:])

  @property
  def substep_hooks_needed(self):
    """Only the breakaway clutch acts between physics substeps; without it a
    control step's substeps can run in one MuJoCo call
    (:class:`graspsuite.environment.GraspEnvironment`)."""
    return self._hand.breakaway_enabled

  def before_substep(self, physics, action, random_state):
    del action, random_state  # Unused.
    if self._hand.breakaway_enabled:
      self._hand.update_breakaway(physics)

  def get_reward(self, physics):
    del physics  # Unused: the world scores nothing; tasks do.
    return 0.0

  # Safety checks (tasks end episodes on them).

  def self_collision(self, physics):
    """True if two robot parts touch: arm links with each other or the hand."""
    return self.robot_failures(physics)[1]

  def joint_limit_reached(self, physics):
    """True if an arm joint is at (within 0.01 rad of) its limit, or the last
    IK step had to hold a joint at its position or speed limit."""
    return self.robot_failures(physics)[0]

  @property
  def checks_robot_safety(self):
    """True where episodes end on the robot's safety (the arm; a floating
    mount with a yaw stop, at the stop); False for a free floating hand."""
    return bool(self._mount.stop_joints)

  @property
  def counts_controller_holds(self):
    """True where the controller's hold at a limit is a joint-limit failure:
    the arm's IK holds; a floating controller's also flag a slide at its rail."""
    return self._mount_kind == "arm"

  @property
  def stop_limits(self):
    """(n, 2) limits of the mount's stop joints, rad (:attr:`ServoMount.stop_joints`)."""
    return self._mount.joint_limits[list(self._mount.stop_joints)]

  def robot_failures(self, physics):
    """(:meth:`joint_limit_reached`, :meth:`self_collision`) of the current
    state, from one :meth:`robot_safety` call; the controller's hold where
    :attr:`counts_controller_holds`."""
    joint_outside, collision = self.robot_safety(physics)
    held = self.counts_controller_holds and self._controller.joint_limit_held
    return held or joint_outside, collision

  def robot_safety(self, physics):
    """(a stop joint within 0.01 rad of its limit, two robot parts touching)
    of the current state, in one compiled call (:func:`safety_flags`)."""
    contact = physics.data.ptr.contact
    return safety_flags(physics.data.ptr.qpos, contact.geom1, contact.geom2,
                        *self._safety_constants(physics))

  def safety_constants(self, physics):
    """What :func:`safety_flags` reads after the state: the stop joints' qpos
    addresses (:attr:`ServoMount.stop_joints`), their bounds (0.01 rad inside
    the limits) and the robot's geom mask; fixed by the compiled model."""
    return self._safety_constants(physics)

  def _lookup_safety_constants(self, physics):
    limits = self.stop_limits
    joints = [self._mount.joints[k] for k in self._mount.stop_joints]
    qposadr = np.array(physics.bind(joints).qposadr if joints else [], dtype=np.int64)
    return (qposadr, limits[:, 0] + JOINT_LIMIT_MARGIN,
            limits[:, 1] - JOINT_LIMIT_MARGIN, self._lookup_robot_mask(physics))

  def target_unreachable(self):
    """True if the last commanded hand pose was outside the mount's reach."""
    return self._controller.status.target_unreachable

  def _lookup_robot_mask(self, physics):
    if not self._mount.geoms:  # a floating mount has no links to collide
      return np.zeros(physics.model.ngeom, dtype=bool)
    geoms = list(self._mount.geoms) + list(self._hand.inner_geoms) + list(self._hand.outer_geoms)
    return geom_mask(physics, geoms)

  # Helpers for subclasses and tests.

  def place_hand(self, physics, xy, yaw, height=None):
    """Teleports the hand to a palm position at the task height; returns the IK result."""
    height = self._hand_height if height is None else height
    return self._controller.reset(physics, (xy[0], xy[1], height), yaw)

  def place_prop(self, physics, xy, yaw):
    """Stands the prop upright on the ground at ``xy`` turned by ``yaw``."""
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    self._prop.set_pose(physics, position=(xy[0], xy[1],
                                           self.object_scale * self._prop.resting_height),
                        quaternion=quat)
    self._prop.set_velocity(physics, velocity=np.zeros(3), angular_velocity=np.zeros(3))
