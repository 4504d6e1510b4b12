"""One control step of many floating-mount hands in one compiled call.

Each hand's step is :func:`~graspsuite.control.hand_motion.floating_command`
on its controller's own state arrays and its world's ``mjData``, as
:meth:`HandMotionController.command` runs it for one hand, followed by the
three finger torques. :class:`FloatingMotionBatch` holds those arrays for N
worlds (views that stay valid while the controllers and datas live) and runs
the N steps in one call, so the per-call cost is paid once per control step,
not once per world. Same kernel, same inputs: the same set-points bit for bit
(``tests/test_hand_motion.py``, ``tests/test_batched.py``).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import typed

from graspsuite.control.hand_motion import floating_command


@numba.njit(cache=True)
def _command_worlds(commands, finger_torques, dt, act, ctrl, target, q_start, q_end, flags, origin,
                    offset, rails, act_ids, position_ids, velocity_ids, finger_ids):
  for i in range(commands.shape[0]):
    floating_command(commands[i, 0], commands[i, 1], commands[i, 2], commands[i, 3], dt, act[i],
                     ctrl[i], target[i], q_start[i], q_end[i], flags[i], origin[i], offset[i],
                     rails[i], act_ids, position_ids, velocity_ids)
    controls = ctrl[i]
    for k in range(finger_ids.shape[0]):
      controls[finger_ids[k]] = finger_torques[i, k]


class FloatingMotionBatch:
  """Commands N floating-mount hands at once.

  Args:
    controllers: one floating-mount
      :class:`~graspsuite.control.hand_motion.HandMotionController` per world
      (reset at least once, so that its IK is built).
    physics: each world's ``dm_control`` physics (rebuild the batch when a
      world's model or data is replaced).
    finger_actuator_ids: the finger torque actuators (the same in every world).
  """

  def __init__(self, controllers, physics, finger_actuator_ids):
    controllers, physics = list(controllers), list(physics)
    if not controllers or len(controllers) != len(physics):
      raise ValueError(f"need one physics per controller and at least one world, got "
                       f"{len(controllers)} controllers and {len(physics)} physics")
    if not all(controller.is_floating for controller in controllers):
      raise ValueError("only floating-mount hands are commanded in one call (the arm's IK "
                       "steps per world)")
    if len({controller.control_timestep for controller in controllers}) != 1:
      raise ValueError("the controllers' control timesteps differ")
    arrays = [controller.step_arrays(world) for controller, world in zip(controllers, physics)]
    ids = arrays[0][7:]
    if any(not all(np.array_equal(a, b) for a, b in zip(ids, other[7:])) for other in arrays):
      raise ValueError("the worlds' servos differ: command each hand through its controller")
    columns = list(zip(*(a[:7] for a in arrays)))  # target, q_start, q_end, flags, origin, offset, rails
    self._state = tuple(typed.List(column) for column in columns)
    self._ids = tuple(np.ascontiguousarray(i, dtype=np.int64) for i in ids)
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
    _command_worlds(commands, finger_torques, self._dt, self._act, self._ctrl, *self._state,
                    *self._ids, self._finger_ids)
