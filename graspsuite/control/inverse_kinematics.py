"""Joint targets for a palm pose: damped least squares for the arm, closed form
for the floating mount.

The palm pose is always horizontal: palm normal ``(cos yaw, sin yaw, 0)``,
the F1/F2 offset axis (hand y) pointing up, the palm centre at a given point.
Both solvers work on a scratch copy of the kinematic state, never on the
simulated one, so the solution depends only on the previous joint target and
the new pose target (deterministic, independent of contact dynamics).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

# Damping of the least-squares solve (m): keeps steps bounded near singularities.
_DLS_DAMPING = 1e-2
# Newton iterations per control step. Warm-started from the last solution, one
# leaves at most 0.3 mm on benchmarks/ik_solvers.py's 1 m/s sweep, and the
# residual does not accumulate: the next step corrects it.
_NEWTON_ITERATIONS = 1
# Null-space pull towards the home posture (1/iteration): resolves the one
# redundant degree of freedom without fighting the pose task.
_POSTURE_GAIN = 0.05
# Margin kept from the joint limits (rad): a target that needs more is a limit hit.
_LIMIT_MARGIN = 0.02
# Residual beyond which the target counts as out of reach.
_REACH_TOLERANCE_POS = 0.005  # m
_REACH_TOLERANCE_ROT = 0.035  # rad, 2 deg


def palm_rotation(yaw):
  """Rotation matrix (columns: hand x, y, z) of a horizontal palm at ``yaw``."""
  c, s = np.cos(yaw), np.sin(yaw)
  return np.array([[-s, 0.0, c], [c, 0.0, s], [0.0, 1.0, 0.0]])


@dataclasses.dataclass
class IKResult:
  qpos: np.ndarray
  position_error: float  # m, palm-centre residual
  rotation_error: float  # rad
  limit_reached: bool  # a joint had to be held at its position limit
  speed_limited: bool = False  # the step was slowed to the joint speed limits

  @property
  def reached(self):
    return (self.position_error <= _REACH_TOLERANCE_POS
            and self.rotation_error <= _REACH_TOLERANCE_ROT)


def _rotation_error(current, target):
  """World-frame axis-angle vector that turns rotation ``current`` into ``target``."""
  quat = np.empty(4)
  mujoco.mju_mat2Quat(quat, (target @ current.T).reshape(-1))
  if quat[0] < 0:
    quat = -quat
  sin_half = np.linalg.norm(quat[1:])
  if sin_half < 1e-12:
    return np.zeros(3)
  return quat[1:] * (2.0 * np.arctan2(sin_half, quat[0]) / sin_half)


class ArmIK:
  """Damped least-squares IK of a palm site over an arm's joints."""

  def __init__(self, physics, joints, palm_site, joint_limits, speed_limits, home_qpos):
    model = physics.model.ptr
    self._model = model
    self._data = mujoco.MjData(model)
    self._data.qpos[:] = model.qpos0
    bound = physics.bind(joints)
    self._qpos_adr = np.array(bound.qposadr, dtype=int)
    self._dof_adr = np.array(bound.dofadr, dtype=int)
    self._site_id = int(physics.bind(palm_site).element_id)
    self._lower = np.asarray(joint_limits)[:, 0] + _LIMIT_MARGIN
    self._upper = np.asarray(joint_limits)[:, 1] - _LIMIT_MARGIN
    self._speed = np.asarray(speed_limits, dtype=float)
    self._home = np.asarray(home_qpos, dtype=float)
    self._jac = np.zeros((6, model.nv))  # rows: translation, rotation
    self._damping = _DLS_DAMPING ** 2 * np.eye(6)

  def forward(self, qpos):
    """Palm (position, rotation) at joint angles ``qpos``."""
    self._data.qpos[self._qpos_adr] = qpos
    mujoco.mj_kinematics(self._model, self._data)
    return (self._data.site_xpos[self._site_id].copy(),
            self._data.site_xmat[self._site_id].reshape(3, 3).copy())

  def solve(self, q_seed, target_pos, target_yaw, dt=None):
    """Joint angles that put the palm at ``target_pos`` with heading ``target_yaw``.

    Args:
      q_seed: previous joint target (the solution is continuous from it).
      target_pos: (3,) palm-centre target, world frame.
      target_yaw: palm heading about world z.
      dt: if given, the step from ``q_seed`` is bounded by the joint speed
        limits over ``dt`` seconds.
    """
    target_rot = palm_rotation(target_yaw)
    q = np.array(q_seed, dtype=float)
    limited = False
    for _ in range(_NEWTON_ITERATIONS):
      pos, rot = self.forward(q)
      error = np.concatenate([target_pos - pos, _rotation_error(rot, target_rot)])
      mujoco.mj_comPos(self._model, self._data)
      mujoco.mj_jacSite(self._model, self._data, self._jac[:3], self._jac[3:], self._site_id)
      jac = self._jac[:, self._dof_adr]
      # J+ = J^T (J J^T + l^2 I)^-1 = ((J J^T + l^2 I)^-1 J)^T, the matrix being symmetric.
      pinv = np.linalg.solve(jac @ jac.T + self._damping, jac).T
      posture = _POSTURE_GAIN * (self._home - q)
      q = q + pinv @ error + posture - pinv @ (jac @ posture)
      clipped = np.clip(q, self._lower, self._upper)
      limited |= bool(np.any(clipped != q))
      q = clipped
    # Reachability is judged on the full step; the speed bound only slows it.
    pos, rot = self.forward(q)
    position_error = float(np.linalg.norm(target_pos - pos))
    rotation_error = float(np.linalg.norm(_rotation_error(rot, target_rot)))
    speed_limited = False
    if dt is not None:
      step = q - q_seed
      ratio = np.max(np.abs(step) / (self._speed * dt))
      if ratio > 1.0:
        q = q_seed + step / ratio
        speed_limited = True
    return IKResult(q, position_error, rotation_error, limited, speed_limited)


class FloatingIK:
  """Closed-form joint targets of the x-y-z-yaw floating mount.

  The yaw body sits at ``origin + (x, y, z)`` turned by ``yaw`` about world z,
  and the palm normal points along world x at yaw 0.
  """

  def __init__(self, physics, joints, palm_site, yaw_body, joint_limits):
    bound_yaw = physics.bind(yaw_body)
    rot = bound_yaw.xmat.reshape(3, 3)
    # Palm centre in the yaw body's frame: constant, as the hand is rigid.
    self._offset = rot.T @ (physics.bind(palm_site).xpos - bound_yaw.xpos)
    self._origin = bound_yaw.xpos - physics.bind(joints).qpos[:3]
    self._limits = np.asarray(joint_limits, dtype=float)

  def forward(self, qpos):
    pos = self._origin + qpos[:3] + _yaw_matrix(qpos[3]) @ self._offset
    return pos, palm_rotation(qpos[3])

  def solve(self, q_seed, target_pos, target_yaw, dt=None):
    del q_seed, dt  # Closed form; the servos bound the speed.
    xyz = np.asarray(target_pos) - self._origin - _yaw_matrix(target_yaw) @ self._offset
    clipped = np.clip(xyz, self._limits[:3, 0], self._limits[:3, 1])
    q = np.concatenate([clipped, [target_yaw]])
    pos, _ = self.forward(q)
    return IKResult(q, float(np.linalg.norm(target_pos - pos)), 0.0,
                    bool(np.any(clipped != xyz)))


def _yaw_matrix(yaw):
  c, s = np.cos(yaw), np.sin(yaw)
  return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
