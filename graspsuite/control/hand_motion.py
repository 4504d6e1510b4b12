"""The low-level loop: 50 Hz hand velocity commands to 500 Hz joint set-points.

At every control step the commanded hand velocity (x, y, yaw rate and an
optional vertical speed for lifting) is integrated into a target palm pose at
the end of the step; inverse kinematics turns that pose into joint targets.
The mount's PD servos then ramp their set-points from the previous joint
target to the new one over the control step, one increment per 2 ms physics
step, inside MuJoCo (integrated-velocity actuators), with the matching joint
velocity as feed-forward: no Python runs per physics step.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from graspsuite.control.inverse_kinematics import ArmIK, FloatingIK
from graspsuite.per_model import PerModel

# Hand speed bounds of the seed paper (section State and Action Space).
MAX_HAND_SPEED = 1.0  # m/s along x and y
MAX_YAW_RATE = 1.0  # rad/s
MAX_LIFT_SPEED = 0.5  # m/s, used by the lift test only


class _ModelParts(typing.NamedTuple):
  solver: ArmIK | FloatingIK
  act_ids: np.ndarray        # activation (integrated set-point) of each position servo
  position_ids: np.ndarray   # position servos
  velocity_ids: np.ndarray   # velocity servos


@dataclasses.dataclass
class MotionStatus:
  """What the last control step could not do (flags, never exceptions)."""
  joint_limit_reached: bool = False  # a joint target was held at its position limit
  speed_limited: bool = False  # the arm could not follow at the commanded speed
  target_unreachable: bool = False  # the commanded pose is out of reach


class HandMotionController:
  """Tracks a horizontal palm pose with a mount's joint servos.

  Args:
    mount: a :class:`~graspsuite.entities.panda_arm.PandaArm` or
      :class:`~graspsuite.entities.floating_mount.FloatingMount`.
    palm_site: the hand's palm-centre site.
    home_qpos: arm posture the redundancy resolution pulls towards (arm only).
    control_timestep: seconds between commands (the set-points ramp over it).
  """

  def __init__(self, mount, palm_site, control_timestep, home_qpos=None):
    self._mount = mount
    self._palm_site = palm_site
    self._home_qpos = home_qpos
    self._control_dt = float(control_timestep)
    self._is_floating = hasattr(mount, "yaw_body")
    self._model_parts = PerModel(self._build_model_parts)
    self.status = MotionStatus()
    self._target_pos = np.zeros(3)
    self._target_yaw = 0.0
    self._q_start = None
    self._q_end = None

  def _build_model_parts(self, physics):
    """The IK solver and the servo actuator indices of the compiled model
    (the set-points are written at every control step)."""
    if self._is_floating:
      solver = FloatingIK(physics, self._mount.joints, self._palm_site, self._mount.yaw_body,
                          self._mount.joint_limits)
    else:
      solver = ArmIK(physics, self._mount.joints, self._palm_site, self._mount.joint_limits,
                     self._mount.joint_speed_limits, self._home_qpos)
    position_ids = np.array(physics.bind(self._mount.position_actuators).element_id)
    velocity_ids = np.array(physics.bind(self._mount.velocity_actuators).element_id)
    return _ModelParts(solver, physics.model.actuator_actadr[position_ids], position_ids,
                       velocity_ids)

  # Accessors.

  @property
  def target_position(self):
    return self._target_pos.copy()

  @property
  def target_yaw(self):
    return self._target_yaw

  @property
  def joint_target(self):
    return None if self._q_end is None else self._q_end.copy()

  # Control.

  def reset(self, physics, palm_position, yaw, q_seed=None):
    """Places the mount so that the palm is at ``palm_position`` with ``yaw``.

    Returns the :class:`~graspsuite.control.inverse_kinematics.IKResult`; the
    mount is teleported there with zero velocity and its servos hold it.
    """
    joints = physics.bind(self._mount.joints)
    if q_seed is None:
      q_seed = self._home_qpos if self._home_qpos is not None else joints.qpos.copy()
    solver = self._model_parts(physics).solver
    result = solver.solve(np.asarray(q_seed, dtype=float), np.asarray(palm_position, dtype=float),
                          float(yaw))
    if not self._is_floating:
      # More Newton passes from the first solution for an exact start.
      for _ in range(10):
        result = solver.solve(result.qpos, np.asarray(palm_position, dtype=float), float(yaw))
    joints.qpos = result.qpos
    joints.qvel = 0.0
    self._target_pos = np.array(palm_position, dtype=float)
    self._target_yaw = float(yaw)
    self._q_start = result.qpos.copy()
    self._q_end = result.qpos.copy()
    self.status = MotionStatus(result.limit_reached, False, not result.reached)
    self._write_setpoints(physics, self._q_end, np.zeros_like(self._q_end))
    return result

  def command(self, physics, vx, vy, yaw_rate, vz=0.0):
    """Integrates one control step of hand velocity into new joint targets."""
    vx = min(max(float(vx), -MAX_HAND_SPEED), MAX_HAND_SPEED)
    vy = min(max(float(vy), -MAX_HAND_SPEED), MAX_HAND_SPEED)
    yaw_rate = min(max(float(yaw_rate), -MAX_YAW_RATE), MAX_YAW_RATE)
    vz = min(max(float(vz), -MAX_LIFT_SPEED), MAX_LIFT_SPEED)
    solver = self._model_parts(physics).solver
    dt = self._control_dt
    x, y, z = self._target_pos
    target_pos = np.array([x + dt * vx, y + dt * vy, z + dt * vz])
    target_yaw = self._target_yaw + dt * yaw_rate
    result = solver.solve(self._q_end, target_pos, target_yaw, dt=dt)
    unreachable = not result.reached
    limit_reached = result.limit_reached
    if unreachable:
      # Out of reach: hold the last reachable target rather than let the
      # target run away from the hand.
      result = solver.solve(self._q_end, self._target_pos, self._target_yaw, dt=dt)
      limit_reached |= result.limit_reached
    elif result.speed_limited:
      # The arm cannot move that fast here: the target advances only as far
      # as the joints got, so it never runs ahead of the hand. The height
      # stays as commanded; the yaw is unwrapped around the last target.
      position, rotation = solver.forward(result.qpos)
      heading = math.atan2(rotation[1, 2], rotation[0, 2])
      self._target_pos = np.array([position[0], position[1], target_pos[2]])
      turn = heading - self._target_yaw
      self._target_yaw += math.atan2(math.sin(turn), math.cos(turn))
    else:
      self._target_pos, self._target_yaw = target_pos, target_yaw
    self.status = MotionStatus(limit_reached, result.speed_limited, unreachable)
    self._q_start = self._q_end
    self._q_end = result.qpos
    self._write_setpoints(physics, self._q_start, (self._q_end - self._q_start) / dt)

  def _write_setpoints(self, physics, q_anchor, qd_ref):
    """Set-points start at ``q_anchor`` and move at ``qd_ref`` until the next call."""
    parts = self._model_parts(physics)
    physics.data.act[parts.act_ids] = q_anchor
    ctrl = physics.data.ctrl
    ctrl[parts.position_ids] = qd_ref
    ctrl[parts.velocity_ids] = qd_ref
