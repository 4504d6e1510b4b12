"""N grasp worlds whose physics runs together, outside the GIL.

:class:`BatchedGraspEnvironment` drives the same composer environments as
:class:`~graspsuite.batched.sequential.SequentialWorlds`, with the same task
code, in the same order per world; only the physics call changes. A control
step is

1. every world's before-step half (:meth:`GraspEnvironment.begin_step`: the
   task's action handling, IK, set-points and pushes), the hands of all
   worlds commanded in one compiled call
   (:class:`~graspsuite.control.motion_batch.MotionBatch`, over the kernel
   each controller runs for itself),
2. one call that advances every world's physics by its ten substeps on
   numba's threads, holding no Python lock
   (:class:`~graspsuite.batched.physics.MultiWorldStepper`),
3. every world's measurements in one compiled call
   (:meth:`BatchStateReader.measure <graspsuite.tasks.batch_state.BatchStateReader.measure>`),
   every world's after-step half (:meth:`GraspEnvironment.end_step`: phases,
   safety, reward, episode end, reading those measurements) and every
   world's policy observation in one more call
   (:meth:`~graspsuite.tasks.batch_state.BatchStateReader.perceive`); worlds
   that hold different objects are read in one such call per object
   (:class:`~graspsuite.tasks.batch_state.GroupedStateReader`).

So the physics of all worlds spreads over the cores while the task code stays
the one definition, shared with the composer tasks; the transitions equal
those of the composer environments bit for bit (``tests/test_batched.py``).
Composer's observation buffers are skipped: the observation is read from the
task directly.
"""

from __future__ import annotations

import time

import numpy as np

from graspsuite.batched.physics import MultiWorldStepper
from graspsuite.batched.worlds import ComposerWorlds
from graspsuite.control.motion_batch import MotionBatch
from graspsuite.tasks.batch_state import GroupedStateReader
from graspsuite.tasks.grasp import GraspTask
from graspsuite.tasks.grasp_world import clip_actions


# The parts of a step, in order (BatchedGraspEnvironment.step's part_seconds).
STEP_PARTS = ("before-step half", "physics", "measurements", "after-step half",
              "policy observation")


class _PartClock:
  """Adds the time since the last lap to ``seconds[part]`` (nothing when None)."""

  def __init__(self, seconds):
    self._seconds = seconds
    self._last = time.perf_counter() if seconds is not None else 0.0

  def lap(self, part):
    if self._seconds is not None:
      now = time.perf_counter()
      self._seconds[part] = self._seconds.get(part, 0.0) + now - self._last
      self._last = now


class BatchedGraspEnvironment(ComposerWorlds):
  """N worlds of one grasp task stepped together (see the module docstring).

  Args:
    task, num_worlds, seed, task_kwargs, props: as :class:`ComposerWorlds`
      (worlds with different props are read in one call per prop).
    physics_threads: threads for the physics (default: one per core).
  """

  def __init__(self, task="train", num_worlds=1, seed=0, task_kwargs=None, physics_threads=None,
               props=None):
    super().__init__(task, num_worlds, seed, task_kwargs, props)
    if self._envs[0].substep_hooks_needed:
      raise ValueError("these worlds act between physics substeps (breakaway=True), which a "
                       "single physics call per control step cannot do: use the composer "
                       "backend (SequentialWorlds, env.backend=composer)")
    self._physics_threads = physics_threads
    self._stepper = None
    self._reader = None
    self._motion = None
    self._stepped_datas = None

  def _after_reset(self, mask):
    # Composer keeps a world's physics across resets unless it recompiles
    # the model; rebuild the stepper only when some world's data changed.
    datas = [env.physics.data.ptr for env in self._envs]
    if self._stepped_datas is None or any(a is not b for a, b in zip(datas, self._stepped_datas)):
      models = [env.physics.model.ptr for env in self._envs]
      self._stepper = MultiWorldStepper(models, datas, self._envs[0].n_sub_steps,
                                        threads=self._physics_threads)
      physics = [env.physics for env in self._envs]
      self._reader = GroupedStateReader(self.tasks, physics)
      tasks = self.tasks
      self._motion = None
      if (all(type(task).before_step is GraspTask.before_step for task in tasks)
          and all(env.before_step_is_the_tasks for env in self._envs)):
        self._motion = MotionBatch([task.controller for task in tasks], physics,
                                   tasks[0].hand.finger_actuator_ids(physics[0]))
      self._stepped_datas = datas

  def step(self, actions, part_seconds=None):
    """One control step of every world (see the module docstring).

    ``part_seconds``: a dict to which the seconds of each part of the step
    (:data:`STEP_PARTS`) are added, for benchmarks.
    """
    clock = _PartClock(part_seconds)
    actions = self._check_actions(actions)
    envs = self._envs
    if self._motion is None:
      for env, action in zip(envs, actions):
        env.begin_step(action)
    else:
      self._begin_steps_in_one_call(actions)
    clock.lap("before-step half")
    diverged = self._stepper.advance()
    clock.lap("physics")
    self._reader.measure()
    clock.lap("measurements")
    out = self._new_step()
    for i, env in enumerate(envs):
      reward, discount, last = env.end_step(bool(diverged[i]))
      self._record_world(out, i, reward, discount, last)
    clock.lap("after-step half")
    out.observation[:] = self._reader.perceive()
    self._last_observation[:] = out.observation
    clock.lap("policy observation")
    return out

  def _begin_steps_in_one_call(self, actions):
    """Every world's before-step half, the hands commanded in one call: what
    ``GraspTask.before_step`` does world by world (prepare the action, clip
    it, command the hand and the fingers, apply the pushes)."""
    prepared = np.empty_like(actions)
    commands = np.empty((self.num_worlds, 4))
    for i, env in enumerate(self._envs):
      env.begin_step_outside()
      task = env.task
      prepared[i] = task.prepare_action(actions[i])
      commands[i, 3] = task.lift_velocity
    clipped = clip_actions(prepared, prepared.shape)
    commands[:, :3] = clipped[:, :3]
    self._motion.command(commands, clipped[:, 3:])
    for env in self._envs:
      env.task.apply_pushes(env.physics)
