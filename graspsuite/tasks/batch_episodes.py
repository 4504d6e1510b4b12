"""The episodes of many grasp worlds advanced in one compiled call.

After each control step every world's task advances its episode
(:func:`~graspsuite.tasks.episode_logic.advance_episode`: counters, the
stable-grasp clock, the held test, the safety checks, the phase's end).
World by world that is a compiled call among a dozen Python ones.
:class:`EpisodeBatch` keeps the counters and phase tables of all worlds in
two arrays whose rows the tasks use as their own
(:meth:`GraspTask.share_episode_state`), advances every world in one call
(:func:`~graspsuite.tasks.episode_logic.advance_worlds`, the same kernel per
world) and hands a world back to its task's Python
(:meth:`GraspTask.finish_episode_step`) only where a phase ended or the
episode failed. Same kernel, same inputs: the episodes are the tasks' own
bit for bit (``tests/test_batched.py``).
"""

from __future__ import annotations

import numpy as np
from numba import typed

from graspsuite.tasks.episode_logic import COUNTERS, MAX_PHASES, advance_worlds
from graspsuite.tasks.grasp import HELD_HEIGHT, OBJECT_BOUNDS


class EpisodeBatch:
  """Advances the episodes of many grasp worlds of one compiled model.

  Args:
    tasks: one :class:`~graspsuite.tasks.grasp.GraspTask` per world, all on the
      same mount and control step, none with a mid-episode move-out push (it
      draws from the task's random state inside the after-step: such worlds
      advance through their own tasks).
    physics: each world's ``dm_control`` physics (its data must outlive this).
  """

  def __init__(self, tasks, physics):
    tasks, physics = list(tasks), list(physics)
    if not tasks or len(tasks) != len(physics):
      raise ValueError(f"need one physics per task and at least one world, got {len(tasks)} "
                       f"tasks and {len(physics)} physics")
    if any(task.has_move_out for task in tasks):
      raise ValueError("a move-out scenario draws its push inside the task's after-step: "
                       "advance its worlds through their own tasks")
    first = tasks[0]
    if any(task.mount_kind != first.mount_kind or task.control_timestep != first.control_timestep
           for task in tasks):
      raise ValueError("the worlds differ in their mount or control step")
    n = len(tasks)
    self._tasks, self._physics = tasks, physics
    self._counters = np.zeros((n, COUNTERS))
    self._phases = np.zeros((n, 2, MAX_PHASES), dtype=np.int64)
    for i, task in enumerate(tasks):
      task.share_episode_state(self._counters[i], self._phases[i])
    self._site_xpos = typed.List([world.data.ptr.site_xpos for world in physics])
    self._centre_site = first.step_state_layout(physics[0])[0]["centre_site"]
    self._arm = first.mount_kind == "arm"
    self._control_dt = first.control_timestep

  def advance(self, worlds, stable, joint_limit, collision):
    """Advances the episodes of ``worlds`` (indices) by the step just taken, from
    each world's stable-grasp test and arm failures (arrays over all worlds)."""
    n = len(self._tasks)
    failure = np.zeros(n, dtype=np.int64)
    ended = np.full(n, -1, dtype=np.int64)
    last = np.zeros(n, dtype=np.bool_)
    advance_worlds(np.asarray(worlds, dtype=np.int64), self._counters, self._phases,
                   np.asarray(stable, dtype=np.bool_), self._site_xpos, self._centre_site,
                   self._arm, np.asarray(joint_limit, dtype=np.bool_),
                   np.asarray(collision, dtype=np.bool_), OBJECT_BOUNDS, HELD_HEIGHT,
                   self._control_dt, failure, ended, last)
    for i in worlds:
      if failure[i] or ended[i] >= 0:
        self._tasks[i].finish_episode_step(int(failure[i]), int(ended[i]), bool(last[i]))
