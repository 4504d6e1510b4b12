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

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.control.inverse_kinematics import (_REACH_TOLERANCE_POS, _REACH_TOLERANCE_ROT,
                                                   ArmIK, FloatingIK, arm_solve,
                                                   floating_joints)
from graspsuite.mujoco_functions import mj_kinematics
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
    # The state a control step carries to the next, in arrays that a compiled
    # step updates in place (:func:`floating_command`, :func:`arm_command`;
    # also for many hands at once: :class:`graspsuite.control.motion_batch.MotionBatch`).
    self._target = np.zeros(4)  # palm target x, y, z (m) and yaw (rad)
    joints = len(mount.joints)
    self._q_start = np.zeros(joints)  # the set-points' ramp: from the last joint target
    self._q_end = np.zeros(joints)  # to the new one
    self._flags = np.zeros(3, dtype=np.bool_)  # MotionStatus of the last step
    self._has_target = False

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
  def status(self):
    """:class:`MotionStatus` of the last control step (or reset)."""
    limit, speed, unreachable = self._flags.tolist()
    return MotionStatus(limit, speed, unreachable)

  @property
  def joint_limit_held(self):
    """True if the last control step held a joint target at its limit
    (``status.joint_limit_reached``, without building the status)."""
    return bool(self._flags[0])

  @property
  def target_position(self):
    return self._target[:3].copy()

  @property
  def target_yaw(self):
    return float(self._target[3])

  @property
  def joint_target(self):
    return self._q_end.copy() if self._has_target else None

  @property
  def is_floating(self):
    return self._is_floating

  @property
  def control_timestep(self):
    """Seconds a command lasts (the set-points ramp over it)."""
    return self._control_dt

  def step_arrays(self, physics):
    """What this mount's compiled control step (:func:`floating_command`, or
    :func:`arm_command`) reads and updates in place, in its order
    after the ``mjData`` arrays: target, q_start, q_end, flags, the IK's
    arguments (the floating mount's geometry, the arm solver's
    :attr:`~graspsuite.control.inverse_kinematics.ArmIK.kernel_arguments`)
    and the servo ids (act, position, velocity). Valid until the model is
    recompiled."""
    parts = self._model_parts(physics)
    solver = parts.solver.geometry if self._is_floating else parts.solver.kernel_arguments
    return ((self._target, self._q_start, self._q_end, self._flags) + tuple(solver)
            + (parts.act_ids, parts.position_ids, parts.velocity_ids))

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
    self._target[:3] = np.asarray(palm_position, dtype=float)
    self._target[3] = float(yaw)
    self._q_start[:] = result.qpos
    self._q_end[:] = result.qpos
    self._has_target = True
    self._flags[:] = (result.limit_reached, False, not result.reached)
    self._write_setpoints(physics, self._q_end, np.zeros_like(self._q_end))
    return result

  def command(self, physics, vx, vy, yaw_rate, vz=0.0):
    """Integrates one control step of hand velocity into new joint targets."""
    step = floating_command if self._is_floating else arm_command
    step(float(vx), float(vy), float(yaw_rate), float(vz), self._control_dt, physics.data.act,
         physics.data.ctrl, *self.step_arrays(physics))

  def _write_setpoints(self, physics, q_anchor, qd_ref):
    """Set-points start at ``q_anchor`` and move at ``qd_ref`` until the next call."""
    parts = self._model_parts(physics)
    physics.data.act[parts.act_ids] = q_anchor
    ctrl = physics.data.ctrl
    ctrl[parts.position_ids] = qd_ref
    ctrl[parts.velocity_ids] = qd_ref


@numba.njit(cache=True)
def _clip(value, bound):
  """``min(max(value, -bound), bound)`` as Python computes it."""
  if -bound > value:
    value = -bound
  if bound < value:
    value = bound
  return value


@numba.njit(cache=True)
def _integrated_target(target, vx, vy, yaw_rate, vz, dt):
  """The palm target (x, y, z, yaw) ``dt`` on from ``target`` at the hand
  velocity, clipped to the paper's bounds."""
  vx = _clip(vx, MAX_HAND_SPEED)
  vy = _clip(vy, MAX_HAND_SPEED)
  yaw_rate = _clip(yaw_rate, MAX_YAW_RATE)
  vz = _clip(vz, MAX_LIFT_SPEED)
  return (target[0] + dt * vx, target[1] + dt * vy, target[2] + dt * vz,
          target[3] + dt * yaw_rate)


@numba.njit(cache=True)
def _ramp_setpoints(q, q_start, q_end, dt, act, ctrl, act_ids, position_ids, velocity_ids):
  """The new joint target ``q`` ends the ramp: ``q_start`` takes ``q_end``,
  ``q_end`` takes ``q``, and the servos' set-points start at ``q_start`` and
  move at the ramp's rate over ``dt`` (as :meth:`HandMotionController._write_setpoints`)."""
  for k in range(q.shape[0]):
    q_start[k] = q_end[k]
    q_end[k] = q[k]
    act[act_ids[k]] = q_start[k]
    rate = (q_end[k] - q_start[k]) / dt
    ctrl[position_ids[k]] = rate
    ctrl[velocity_ids[k]] = rate


@numba.njit(cache=True)
def floating_command(vx, vy, yaw_rate, vz, dt, act, ctrl, target, q_start, q_end, flags, origin,
                     offset, rails, act_ids, position_ids, velocity_ids):
  """One control step of a floating mount's hand, in place.

  Integrates the hand velocity (clipped to the paper's bounds) over ``dt``
  into the palm ``target`` (x, y, z, yaw), solves the mount's joints in closed
  form (:func:`~graspsuite.control.inverse_kinematics.floating_joints`) and
  writes the servos' set-point ramp from ``q_end`` to the new joints into
  ``act`` and ``ctrl`` (a ``mjData``'s arrays). An unreachable target (beyond
  a rail) is not taken: the joints hold the last reachable one. A yaw past
  the yaw's stop is held at the stop. ``flags``: (a rail clipped a slide or
  the yaw, speed limited (never here), target unreachable).
  """
  x, y, z, yaw = _integrated_target(target, vx, vy, yaw_rate, vz, dt)
  q = np.empty(q_end.shape[0])
  error, limited = floating_joints(x, y, z, yaw, origin, offset, rails, q)
  unreachable = not error <= _REACH_TOLERANCE_POS
  if unreachable:
    _, held = floating_joints(target[0], target[1], target[2], target[3], origin, offset, rails,
                              q)
    limited = limited or held
  else:
    target[0], target[1], target[2], target[3] = x, y, z, q[3]  # the yaw as far as its stop
  flags[0], flags[1], flags[2] = limited, False, unreachable
  _ramp_setpoints(q, q_start, q_end, dt, act, ctrl, act_ids, position_ids, velocity_ids)


@numba.njit(nogil=True, cache=True)
def arm_command(vx, vy, yaw_rate, vz, dt, act, ctrl, target, q_start, q_end, flags, model, data,
                qpos, site_xpos, site_xmat, qpos_index, dof_index, site_id, jac, jac_rows,
                inverse_speed, home, lower, upper, damping, act_ids, position_ids, velocity_ids):
  """One control step of an arm-mounted hand, in place: ``arm_command(vx, vy,
  yaw_rate, vz, dt, act, ctrl, *controller.step_arrays(physics))``.

  As :func:`floating_command`, with the damped least-squares IK
  (:func:`~graspsuite.control.inverse_kinematics.arm_solve`): an unreachable
  target is not taken (the joints go towards the last reachable one), and
  where the joint speed limits slowed the step the target advances only as
  far as the joints got (at the commanded height; the yaw unwrapped around
  the last target), so it never runs ahead of the hand.
  """
  x, y, z, yaw = _integrated_target(target, vx, vy, yaw_rate, vz, dt)
  q = np.empty(q_end.shape[0])
  position_error, rotation_error, limited, speed_limited = arm_solve(
      model, data, qpos, site_xpos, site_xmat, qpos_index, dof_index, site_id, jac, jac_rows,
      inverse_speed, home, lower, upper, damping, q_end, x, y, z, yaw, dt, q)
  unreachable = not (position_error <= _REACH_TOLERANCE_POS
                     and rotation_error <= _REACH_TOLERANCE_ROT)
  if unreachable:
    _, _, held, speed_limited = arm_solve(
        model, data, qpos, site_xpos, site_xmat, qpos_index, dof_index, site_id, jac, jac_rows,
        inverse_speed, home, lower, upper, damping, q_end, target[0], target[1], target[2],
        target[3], dt, q)
    limited = limited or held
  elif speed_limited:
    for k in range(qpos_index.shape[0]):  # the palm where the joints got
      qpos[qpos_index[k]] = q[k]
    mj_kinematics(model, data)
    heading = math.atan2(site_xmat[site_id, 5], site_xmat[site_id, 2])
    turn = heading - target[3]
    target[0], target[1], target[2] = site_xpos[site_id, 0], site_xpos[site_id, 1], z
    target[3] = target[3] + math.atan2(math.sin(turn), math.cos(turn))
  else:
    target[0], target[1], target[2], target[3] = x, y, z, yaw
  flags[0], flags[1], flags[2] = limited, speed_limited, unreachable
  _ramp_setpoints(q, q_start, q_end, dt, act, ctrl, act_ids, position_ids, velocity_ids)
