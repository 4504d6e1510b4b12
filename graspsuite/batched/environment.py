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
   every world's after-step half in one more (the episode bookkeeping of all
   worlds, which their tasks keep as rows of one
   :class:`~graspsuite.tasks.episode_state.EpisodeState`, advanced by the
   kernel each task runs on its own row:
   :func:`~graspsuite.tasks.episode_state.advance_episodes`: phases, safety,
   reward, episode end, reading those measurements) and every world's policy
   observation in one more
   (:meth:`~graspsuite.tasks.batch_state.BatchStateReader.perceive`), worlds
   that hold different objects included (each with its own model's ids;
   :class:`~graspsuite.tasks.batch_state.GroupedStateReader` makes one such
   call per group of task settings).

So the physics of all worlds spreads over the cores while the task code stays
the one definition, shared with the composer tasks; the transitions equal
those of the composer environments bit for bit (``tests/test_batched.py``).
Composer's observation buffers are skipped: the observation is read from the
task directly.
"""

from __future__ import annotations

import time

import numpy as np
from numba import typed

from graspsuite.batched.physics import MultiWorldStepper
from graspsuite.batched.worlds import ComposerWorlds
from graspsuite.control.motion_batch import MotionBatch
from graspsuite.tasks import scenarios
from graspsuite.tasks.batch_state import GroupedStateReader
from graspsuite.tasks.episode_state import (FAILURE, PHYSICS, STABLE_SINCE, EpisodeState,
                                            advance_episodes, apply_pushes_of_worlds)
from graspsuite.tasks.grasp import HELD_HEIGHT, OBJECT_BOUNDS, GraspTask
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
      (worlds with different props are read in the same calls).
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
    self._episodes = self._gather_episode_states()
    self._late_views = [i for i, task in enumerate(self.tasks)
                        if "observation_latency" in task.randomization.factors]

  def _gather_episode_states(self):
    """One :class:`EpisodeState` whose row ``i`` world ``i``'s task keeps, where
    the tasks' after-step work is :meth:`GraspTask.after_step` alone (else
    None: each world's own after-step half runs)."""
    tasks, envs = self.tasks, self._envs
    if not (all(type(task).after_step is GraspTask.after_step for task in tasks)
            and all(env.after_step_is_the_tasks and env.time_limit == float("inf")
                    for env in envs)
            and len({task.control_timestep for task in tasks}) == 1
            and len({task.mount_kind for task in tasks}) == 1
            and all(np.array_equal(task.stop_limits, tasks[0].stop_limits) for task in tasks)):
      return None
    episodes = EpisodeState(len(tasks))
    for i, task in enumerate(tasks):
      task.use_episode_state(episodes, i)
    self._weights = np.stack([task.reward_weights.as_array() for task in tasks])
    self._stable_breaks = np.array([task.stable_break_steps for task in tasks], dtype=np.int64)
    self._control_timestep = tasks[0].control_timestep
    self._check_robot = tasks[0].checks_robot_safety
    self._controller_holds = tasks[0].counts_controller_holds
    self._controllers = [task.controller for task in tasks]
    self._move_out_worlds = [i for i, task in enumerate(tasks)
                             if task.scenario.disturbance == scenarios.MOVE_OUT]
    return episodes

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
      if self._episodes is not None:
        self._xfrc_applied = typed.List([env.physics.data.xfrc_applied for env in self._envs])
        self._prop_bodies = np.array([task.prop_body_id(env.physics)
                                      for task, env in zip(tasks, self._envs)], dtype=np.int64)

  def step(self, actions, part_seconds=None, before_physics=None):
    """One control step of every world (see the module docstring).

    ``part_seconds``: a dict to which the seconds of each part of the step
    (:data:`STEP_PARTS`) are added, for benchmarks. ``before_physics``: a
    callable, called with no arguments between the before-step half and the
    physics call, when every world's commands and pushes of the step are set
    (:class:`~graspsuite.batched.recording.PhysicsCallRecorder` records the
    physics calls' inputs there); outside the parts' clock.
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
    if before_physics is not None:
      before_physics()
      clock = _PartClock(part_seconds)
    diverged = self._stepper.advance()
    clock.lap("physics")
    measured = self._reader.measure()
    clock.lap("measurements")
    out = self._new_step()
    if self._episodes is None:
      for i, env in enumerate(envs):
        reward, discount, last = env.end_step(bool(diverged[i]))
        self._record_world(out, i, reward, discount, last)
    else:
      self._end_steps_in_one_call(diverged, measured, out)
    clock.lap("after-step half")
    out.observation[:] = self._reader.perceive(measured.key_points)
    for i in self._late_views:  # observation latency: the state each task's line gives back
      out.observation[i] = envs[i].task.policy_observation(envs[i].physics)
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
    if self._episodes is None:
      for env in self._envs:
        env.task.apply_pushes(env.physics)
    else:  # GraspTask.apply_pushes of every world
      apply_pushes_of_worlds(self._episodes.counters, *self._episodes.pushes(),
                             self._control_timestep, self._xfrc_applied, self._prop_bodies)

  def _end_steps_in_one_call(self, diverged, measured, out):
    """Every world's after-step half in one call: what ``GraspEnvironment.end_step``
    does world by world (the task's after-step bookkeeping, then reward,
    discount and episode end), on the tasks' rows of one :class:`EpisodeState`."""
    envs = self._envs
    for i in self._move_out_worlds:
      envs[i].task.check_move_out(envs[i].physics)
    safety = measured.safety
    joint_limit = safety[:, 0].copy()
    if self._controller_holds:
      joint_limit |= np.array([c.joint_limit_held for c in self._controllers])
    advance_episodes(*self._episodes.fields(), self._control_timestep, measured.stable,
                     self._stable_breaks, joint_limit, safety[:, 1].copy(), self._check_robot,
                     measured.centre, OBJECT_BOUNDS, HELD_HEIGHT,
                     np.asarray(diverged, dtype=np.bool_), measured.terms, self._weights,
                     out.reward, out.discount, out.last)
    for env, last in zip(envs, out.last.tolist()):
      env.end_step_outside(last)
    out.reward_terms[:] = measured.terms
    out.stable_grasp[:] = ~np.isnan(self._episodes.times[:, STABLE_SINCE])
    out.physics_error[:] = out.last & (self._episodes.counters[:, FAILURE] == PHYSICS)
