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
import math

import mujoco
import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.mujoco_functions import mj_comPos, mj_jacSite, mj_kinematics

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
  return _rotation_error_kernel(np.ascontiguousarray(current, dtype=float).reshape(3, 3),
                                np.ascontiguousarray(target, dtype=float).reshape(3, 3))


@numba.njit(cache=True)
def _rotation_error_kernel(current, target):
  relative = np.empty((3, 3))
  for i in range(3):
    for j in range(3):
      relative[i, j] = (target[i, 0] * current[j, 0] + target[i, 1] * current[j, 1]
                        + target[i, 2] * current[j, 2])
  # Quaternion of the relative rotation (Shepperd's method), then the
  # axis-angle of the shorter way round.
  trace = relative[0, 0] + relative[1, 1] + relative[2, 2]
  if trace > 0.0:
    root = math.sqrt(trace + 1.0) * 2.0
    w = 0.25 * root
    x = (relative[2, 1] - relative[1, 2]) / root
    y = (relative[0, 2] - relative[2, 0]) / root
    z = (relative[1, 0] - relative[0, 1]) / root
  elif relative[0, 0] > relative[1, 1] and relative[0, 0] > relative[2, 2]:
    root = math.sqrt(1.0 + relative[0, 0] - relative[1, 1] - relative[2, 2]) * 2.0
    w = (relative[2, 1] - relative[1, 2]) / root
    x = 0.25 * root
    y = (relative[0, 1] + relative[1, 0]) / root
    z = (relative[0, 2] + relative[2, 0]) / root
  elif relative[1, 1] > relative[2, 2]:
    root = math.sqrt(1.0 + relative[1, 1] - relative[0, 0] - relative[2, 2]) * 2.0
    w = (relative[0, 2] - relative[2, 0]) / root
    x = (relative[0, 1] + relative[1, 0]) / root
    y = 0.25 * root
    z = (relative[1, 2] + relative[2, 1]) / root
  else:
    root = math.sqrt(1.0 + relative[2, 2] - relative[0, 0] - relative[1, 1]) * 2.0
    w = (relative[1, 0] - relative[0, 1]) / root
    x = (relative[0, 2] + relative[2, 0]) / root
    y = (relative[1, 2] + relative[2, 1]) / root
    z = 0.25 * root
  if w < 0.0:
    w, x, y, z = -w, -x, -y, -z
  out = np.zeros(3)
  sin_half = math.sqrt(x * x + y * y + z * z)
  if sin_half >= 1e-12:
    scale = 2.0 * math.atan2(sin_half, w) / sin_half
    out[0], out[1], out[2] = x * scale, y * scale, z * scale
  return out


@numba.njit(cache=True)
def _pose_error_kernel(site_pos, site_xmat, target_pos, target_rot):
  """(6,) palm position error and world-frame rotation error."""
  error = np.empty(6)
  error[:3] = target_pos - site_pos
  error[3:] = _rotation_error_kernel(site_xmat.reshape(3, 3), target_rot)
  return error


@numba.njit(cache=True)
def _dls_step(jac, error, q, home, lower, upper, damping, posture_gain):
  """One damped least-squares step with a null-space posture pull.

  Solves ``(J J^T + l^2 I) y = e - J p`` by Cholesky and returns
  ``clip(q + J^T y + p)`` and whether the clip changed it; ``p`` is the pull
  towards ``home``. ``jac``: (6, n) over the arm's joints.
  """
  rows, cols = jac.shape
  posture = posture_gain * (home - q)
  # Plain loops: at 6 x 7 they beat a BLAS call.
  normal = np.empty((rows, rows))
  rhs = np.empty(rows)
  for i in range(rows):
    total = error[i]
    for k in range(cols):
      total -= jac[i, k] * posture[k]
    rhs[i] = total
    for j in range(i + 1):
      total = 0.0
      for k in range(cols):
        total += jac[i, k] * jac[j, k]
      normal[i, j] = total
    normal[i, i] += damping
  # In-place Cholesky factor (lower triangle: only it was filled) and the two
  # triangular solves.
  for i in range(rows):
    for j in range(i + 1):
      total = normal[i, j]
      for k in range(j):
        total -= normal[i, k] * normal[j, k]
      normal[i, j] = math.sqrt(total) if i == j else total / normal[j, j]
  y = np.empty(rows)
  for i in range(rows):
    total = rhs[i]
    for k in range(i):
      total -= normal[i, k] * y[k]
    y[i] = total / normal[i, i]
  for i in range(rows - 1, -1, -1):
    total = y[i]
    for k in range(i + 1, rows):
      total -= normal[k, i] * y[k]
    y[i] = total / normal[i, i]
  result = q + posture
  for k in range(cols):
    for i in range(rows):
      result[k] += jac[i, k] * y[i]
  limited = False
  for i in range(cols):
    if result[i] < lower[i]:
      result[i] = lower[i]
      limited = True
    elif result[i] > upper[i]:
      result[i] = upper[i]
      limited = True
  return result, limited


class ArmIK:
  """Damped least-squares IK of a palm site over an arm's joints.

  One step solves ``(J J^T + l^2 I) y = e - J p`` and moves the joints by
  ``J^T y + p``: the damped pseudo-inverse applied to the pose error ``e``
  plus the posture pull ``p`` projected onto the task's null space. MuJoCo
  computes the kinematics and the Jacobian; the small linear algebra is
  compiled (numba), as NumPy's per-call overhead dominates at 6 x 7.
  """

  def __init__(self, physics, joints, palm_site, joint_limits, speed_limits, home_qpos):
    model = physics.model.ptr
    self._model = model
    self._data = mujoco.MjData(model)
    self._data.qpos[:] = model.qpos0
    bound = physics.bind(joints)
    self._site_id = int(physics.bind(palm_site).element_id)
    self._lower = np.asarray(joint_limits, dtype=float)[:, 0] + _LIMIT_MARGIN
    self._upper = np.asarray(joint_limits, dtype=float)[:, 1] - _LIMIT_MARGIN
    self._inverse_speed = 1.0 / np.asarray(speed_limits, dtype=float)
    self._home = np.asarray(home_qpos, dtype=float)
    self._jac = np.zeros((6, model.nv))  # rows: translation, rotation
    # Addresses of its translation and rotation halves, for mj_jacSite.
    self._jac_rows = np.array([self._jac.ctypes.data, self._jac[3:].ctypes.data], dtype=np.int64)
    self._qpos_index = np.asarray(bound.qposadr, dtype=np.int64).reshape(-1)
    self._dof_index = np.asarray(bound.dofadr, dtype=np.int64).reshape(-1)
    self._damping = _DLS_DAMPING ** 2

  def solve(self, q_seed, target_pos, target_yaw, dt=None):
    """Joint angles that put the palm at ``target_pos`` with heading ``target_yaw``.

    Args:
      q_seed: previous joint target (the solution is continuous from it).
      target_pos: (3,) palm-centre target, world frame.
      target_yaw: palm heading about world z.
      dt: if given, the step from ``q_seed`` is bounded by the joint speed
        limits over ``dt`` seconds.
    """
    tx, ty, tz = (float(v) for v in target_pos)
    q = np.empty(len(self._home))
    position_error, rotation_error, limited, speed_limited = arm_solve(
        *self.kernel_arguments, np.asarray(q_seed, dtype=float), tx, ty, tz, float(target_yaw),
        -1.0 if dt is None else float(dt), q)
    return IKResult(q, position_error, rotation_error, limited, speed_limited)

  @property
  def kernel_arguments(self):
    """The leading arguments of :func:`arm_solve` for this solver:
    its scratch model and data (addresses and arrays), ids, Jacobian and limits."""
    data = self._data
    return (self._model._address, data._address, data.qpos, data.site_xpos, data.site_xmat,  # pylint: disable=protected-access
            self._qpos_index, self._dof_index, self._site_id, self._jac, self._jac_rows,
            self._inverse_speed, self._home, self._lower, self._upper, self._damping)


@numba.njit(nogil=True, cache=True)
def arm_solve(model, data, qpos, site_xpos, site_xmat, qpos_index, dof_index, site_id, jac,
              jac_rows, inverse_speed, home, lower, upper, damping, q_seed, tx, ty, tz, yaw, dt,
              q_out):
  """:meth:`ArmIK.solve` compiled: ``arm_solve(*ik.kernel_arguments, q_seed,
  tx, ty, tz, yaw, dt, q_out)`` fills ``q_out`` and returns (position error,
  rotation error, limited, speed limited); ``dt <= 0`` leaves the speed
  unbounded.

  Newton passes of damped least squares from ``q_seed`` on the solver's
  scratch ``mjData`` (MuJoCo's kinematics and site Jacobian), the residual at
  the result, then the joint speed bound over ``dt``.
  """
  c, s = math.cos(yaw), math.sin(yaw)
  target_rot = np.array([[-s, 0.0, c], [c, 0.0, s], [0.0, 1.0, 0.0]])  # palm_rotation(yaw)
  target_pos = np.array([tx, ty, tz])
  columns = np.empty((6, dof_index.shape[0]))
  q = q_seed
  limited = False
  for _ in range(_NEWTON_ITERATIONS):
    for k in range(qpos_index.shape[0]):
      qpos[qpos_index[k]] = q[k]
    mj_kinematics(model, data)
    error = _pose_error_kernel(site_xpos[site_id], site_xmat[site_id], target_pos, target_rot)
    mj_comPos(model, data)
    mj_jacSite(model, data, jac_rows[0], jac_rows[1], np.int32(site_id))
    for i in range(6):
      for k in range(dof_index.shape[0]):
        columns[i, k] = jac[i, dof_index[k]]
    q, clipped = _dls_step(columns, error, q, home, lower, upper, damping, _POSTURE_GAIN)
    limited = limited or clipped
  for k in range(qpos_index.shape[0]):
    qpos[qpos_index[k]] = q[k]
  mj_kinematics(model, data)
  error = _pose_error_kernel(site_xpos[site_id], site_xmat[site_id], target_pos, target_rot)
  position_error = math.sqrt(error[0] ** 2 + error[1] ** 2 + error[2] ** 2)
  rotation_error = math.sqrt(error[3] ** 2 + error[4] ** 2 + error[5] ** 2)
  speed_limited = False
  if dt > 0.0:
    step = q - q_seed
    ratio = (np.abs(step) * inverse_speed).max() / dt
    if ratio > 1.0:
      q = q_seed + step / ratio
      speed_limited = True
  q_out[:] = q
  return position_error, rotation_error, limited, speed_limited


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
    self._rails = np.ascontiguousarray(self._limits[:4])  # the slides' and the yaw's

  def solve(self, q_seed, target_pos, target_yaw, dt=None):
    del q_seed, dt  # Closed form; the servos bound the speed.
    tx, ty, tz = (float(v) for v in target_pos)
    q = np.empty(4)
    error, limited = floating_joints(tx, ty, tz, float(target_yaw), self._origin, self._offset,
                                     self._rails, q)
    return IKResult(q, error, 0.0, limited)

  @property
  def geometry(self):
    """(origin (3,), palm offset in the yaw body (3,), rails (4, 2)) of :func:`floating_joints`."""
    return self._origin, self._offset, self._rails


@numba.njit(cache=True)
def floating_joints(tx, ty, tz, yaw, origin, offset, rails, q):
  """The floating mount's joints (x, y, z slides, yaw) that put the palm at
  ``(tx, ty, tz)`` with heading ``yaw``: fills ``q`` (4,); returns (how far
  the palm misses the target, m, whether a rail clipped a slide or the yaw).

  The yaw is clipped to ``rails[3]`` (its stop; infinite where it has none);
  slides = target - origin - R_z(yaw) offset, clipped to ``rails[:3]``; the
  palm then misses the target by exactly what the clip removed.
  """
  limited = False
  if yaw < rails[3, 0]:
    yaw, limited = rails[3, 0], True
  if yaw > rails[3, 1]:
    yaw, limited = rails[3, 1], True
  c, s = math.cos(yaw), math.sin(yaw)
  ox, oy, oz = offset[0], offset[1], offset[2]
  wanted = (tx - origin[0] - (c * ox - s * oy), ty - origin[1] - (s * ox + c * oy),
            tz - origin[2] - oz)
  error = 0.0
  for k in range(3):
    value = wanted[k]
    if rails[k, 0] > value:
      value = rails[k, 0]
    if rails[k, 1] < value:
      value = rails[k, 1]
    q[k] = value
    error += (wanted[k] - value) * (wanted[k] - value)
    limited = limited or value != wanted[k]
  q[3] = yaw
  return math.sqrt(error), limited
