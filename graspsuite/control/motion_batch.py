"""One control step of many hands in one compiled call.

Each hand's step is its controller's own compiled step
(:func:`~graspsuite.control.hand_motion.floating_command` or
:func:`~graspsuite.control.hand_motion.arm_command`) on the
controller's state arrays and its world's ``mjData``, as
:meth:`HandMotionController.command` runs it for one hand, followed by the
three finger torques. :class:`MotionBatch` holds those arrays for N worlds
(views that stay valid while the controllers and datas live) and runs the N
steps in one call, so the per-call cost is paid once per control step, not
once per world. Same kernels, same inputs: the same set-points bit for bit
(``tests/test_hand_motion.py``, ``tests/test_batched.py``).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import typed

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.control.hand_motion import arm_command, floating_command

# Which of HandMotionController.step_arrays' entries are each world's own
# (the rest, ids and limits, are the same in every world of one model):
# target, q_start, q_end, flags, then the IK's arguments.
_OWN = {
    "floating": frozenset(range(7)),  # + origin, offset, rails
    # + scratch model and data (addresses), its qpos, site_xpos, site_xmat,
    # and the Jacobian with its rows' addresses
    "arm": frozenset(range(9)) | {12, 13},
}


@numba.njit(cache=True)
def _floating_worlds(commands, finger_torques, finger_ids, dt, act, ctrl, target, q_start, q_end,
                     flags, origin, offset, rails, act_ids, position_ids, velocity_ids):
  for i in range(commands.shape[0]):
    floating_command(commands[i, 0], commands[i, 1], commands[i, 2], commands[i, 3], dt, act[i],
                     ctrl[i], target[i], q_start[i], q_end[i], flags[i], origin[i], offset[i],
                     rails[i], act_ids, position_ids, velocity_ids)
    _set_fingers(ctrl[i], finger_ids, finger_torques[i])


@numba.njit(cache=True)
def _set_fingers(controls, finger_ids, torques):
  for k in range(finger_ids.shape[0]):
    controls[finger_ids[k]] = torques[k]


@numba.njit(nogil=True, cache=True)
def _arm_worlds(commands, finger_torques, finger_ids, dt, act, ctrl, target, q_start, q_end, flags,
                model, data, qpos, site_xpos, site_xmat, qpos_index, dof_index, site_id, jac,
                jac_rows, inverse_speed, home, lower, upper, damping, act_ids, position_ids,
                velocity_ids):
  for i in range(commands.shape[0]):
    arm_command(commands[i, 0], commands[i, 1], commands[i, 2], commands[i, 3], dt, act[i],
                ctrl[i], target[i], q_start[i], q_end[i], flags[i], model[i], data[i], qpos[i],
                site_xpos[i], site_xmat[i], qpos_index, dof_index, site_id, jac[i], jac_rows[i],
                inverse_speed, home, lower, upper, damping, act_ids, position_ids, velocity_ids)
    _set_fingers(ctrl[i], finger_ids, finger_torques[i])


def _same(a, b):
  return np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b


class MotionBatch:
  """Commands N hands of one kind of mount (all floating, or all arm) at once.

  Args:
    controllers: one :class:`~graspsuite.control.hand_motion.HandMotionController`
      per world (reset at least once, so that its IK is built).
    physics: each world's ``dm_control`` physics (rebuild the batch when a
      world's model or data is replaced).
    finger_actuator_ids: the finger torque actuators (the same in every world).
  """

  def __init__(self, controllers, physics, finger_actuator_ids):
    controllers, physics = list(controllers), list(physics)
    if not controllers or len(controllers) != len(physics):
      raise ValueError(f"need one physics per controller and at least one world, got "
                       f"{len(controllers)} controllers and {len(physics)} physics")
    kinds = {controller.is_floating for controller in controllers}
    if len(kinds) != 1:
      raise ValueError("the hands must all be on floating mounts or all on arms")
    if len({controller.control_timestep for controller in controllers}) != 1:
      raise ValueError("the controllers' control timesteps differ")
    self._floating = kinds.pop()
    own = _OWN["floating" if self._floating else "arm"]
    arrays = [controller.step_arrays(world) for controller, world in zip(controllers, physics)]
    arguments = []
    for k, first in enumerate(arrays[0]):
      column = [a[k] for a in arrays]
      if k not in own:
        if not all(_same(first, other) for other in column):
          raise ValueError("the worlds' mounts differ: command each hand through its controller")
        arguments.append(first)
      elif isinstance(first, np.ndarray) and first.ndim:
        arguments.append(np.stack(column) if k == 13 and not self._floating  # jac row addresses
                         else typed.List(column))
      else:  # the arm's scratch model and data, by address
        arguments.append(np.array(column, dtype=np.int64))
    self._arguments = tuple(arguments)
    self._finger_ids = np.ascontiguousarray(finger_actuator_ids, dtype=np.int64)
    self._act = typed.List([world.data.act for world in physics])
    self._ctrl = typed.List([world.data.ctrl for world in physics])
    self._dt = controllers[0].control_timestep
    self._num_worlds = len(controllers)

  @property
  def num_worlds(self):
    return self._num_worlds

  def command(self, commands, finger_torques):
    """``commands`` (N, 4): v_x, v_y, yaw rate, v_z of each hand (clipped to the
    controller's bounds); ``finger_torques`` (N, 3), N m."""
    commands = np.ascontiguousarray(commands, dtype=float)
    finger_torques = np.ascontiguousarray(finger_torques, dtype=float)
    if commands.shape != (self._num_worlds, 4) or finger_torques.shape != (
        self._num_worlds, self._finger_ids.shape[0]):
      raise ValueError(f"need commands ({self._num_worlds}, 4) and finger torques "
                       f"({self._num_worlds}, {self._finger_ids.shape[0]}), got "
                       f"{commands.shape} and {finger_torques.shape}")
    kernel = _floating_worlds if self._floating else _arm_worlds
    kernel(commands, finger_torques, self._finger_ids, self._dt, self._act, self._ctrl,
           *self._arguments)
