"""The composer environment of the suite: all physics substeps of a control
step in one MuJoCo call.

``composer.Environment.step`` runs a Python loop over the substeps of a
control step (ten 2 ms steps per 20 ms action here): per substep it calls the
substep hooks, steps the physics inside an invalid-state check and advances
the observation updater. With this suite's light physics (one hand, one prop,
~14 us per substep) that loop costs more than the physics itself.

:class:`GraspEnvironment` keeps composer's semantics and takes a fast path
when nothing can observe the intermediate substeps: the task declares that it
needs no substep hooks (``task.substep_hooks_needed`` is False), no entity or
extra substep hook is registered, and no observable is scheduled before the
last substep (the default for observables with ``update_interval=1`` and a
buffer of one). It then calls ``physics.step(n_sub_steps)``, one
``mj_step`` call for the whole control step, and fast-forwards the updater's
step counter. Otherwise it falls back to composer's loop. Both paths give
bitwise identical trajectories (``tests/test_environment.py``).

When MuJoCo reports an unstable state (a bad-qacc or non-finite warning) and
the environment was built not to raise (the suite's default), the step ends
the episode with reward 0 and discount 0, as composer does, and a task with a
``physics_diverged()`` method is told, so that it can record why the episode
ended (:class:`~graspsuite.tasks.grasp.GraspTask` sets
``terminated_by="physics"``).

A batched driver (:class:`~graspsuite.batched.BatchedGraspEnvironment`) runs
the same step in two halves around its own physics call for many worlds:
:meth:`GraspEnvironment.begin_step` and :meth:`GraspEnvironment.end_step`.
"""

from __future__ import annotations

import dm_env
from absl import logging
from dm_control import composer
from dm_control.rl import control


class GraspEnvironment(composer.Environment):
  """``composer.Environment`` with a single-call physics step per control step."""

  def __init__(self, task, *args, single_call_substeps=True, **kwargs):
    """Args as ``composer.Environment``; ``single_call_substeps=False`` forces
    composer's per-substep loop (for comparison and debugging)."""
    super().__init__(task, *args, **kwargs)
    self._single_call_substeps = bool(single_call_substeps)

  @property
  def single_call_substeps(self):
    return self._single_call_substeps

  @property
  def substep_hooks_needed(self):
    """True if the task or an entity acts between physics substeps (the
    breakaway clutch): then no single physics call may cover a control step."""
    if getattr(self._task, "substep_hooks_needed", True):
      return True
    hooks = self._hooks
    # pylint: disable=protected-access
    return any(hook.entity_hooks or hook.extra_hooks
               for hook in (hooks._before_substep, hooks._after_substep))

  def _substeps_unobserved(self):
    """True if no hook or observable needs the intermediate substeps."""
    if self.substep_hooks_needed:
      return False
    # pylint: disable=protected-access
    updater = self._observation_updater
    last = updater._step_counter + self._n_sub_steps
    for enabled in updater._enabled_list:
      schedule = enabled.update_schedule
      if schedule and schedule[0][0] < last:
        return False
    # pylint: enable=protected-access
    return True

  def step(self, action):
    if self._reset_next_step or not self._single_call_substeps:
      return super().step(action)
    self._hooks.before_step(self._physics_proxy, action, self._random_state)
    updater = self._observation_updater
    updater.prepare_for_next_control_step()
    if self._substeps_unobserved():
      physics_is_divergent = self._advance_physics(self._single_call)
      updater._step_counter += self._n_sub_steps - 1  # pylint: disable=protected-access
    else:
      physics_is_divergent = self._advance_physics(lambda: self._substep_loop(action))
    return self._finish_step(physics_is_divergent)

  # A control step in two halves, for a driver that advances the physics of
  # many worlds itself (graspsuite.batched). Together with the driver's
  # physics call they do what step() does, minus composer's observation
  # buffers: the driver reads the task's policy observation directly.

  def begin_step(self, action):
    """The first half of :meth:`step`: the before-step hooks. The caller then
    advances the physics by :attr:`n_sub_steps` (as ``physics.step`` does) and
    calls :meth:`end_step`. Composer's observation buffers are not updated by
    the halves: a world stepped this way is reset before :meth:`step` is used
    again."""
    if self._reset_next_step:
      raise RuntimeError("the episode has ended: reset the environment before stepping it")
    self._hooks.before_step(self._physics_proxy, action, self._random_state)

  @property
  def before_step_is_the_tasks(self):
    """True if no entity or extra hook acts before a step: the task's
    ``before_step`` is all that :meth:`begin_step` does."""
    hooks = self._hooks._before_step  # pylint: disable=protected-access
    return not (hooks.entity_hooks or hooks.extra_hooks)

  def begin_step_outside(self):
    """:meth:`begin_step` for a driver that does the task's before-step work
    itself (the batched backend commands many worlds' hands in one call):
    checks that the episode runs and counts the step as composer's hooks do.
    Only while :attr:`before_step_is_the_tasks`."""
    if self._reset_next_step:
      raise RuntimeError("the episode has ended: reset the environment before stepping it")
    self._hooks._episode_step_count += 1  # pylint: disable=protected-access

  @property
  def time_limit(self):
    """Seconds after which an episode is truncated (composer's ``time_limit``)."""
    return self._time_limit

  @property
  def after_step_is_the_tasks(self):
    """True if no entity or extra hook acts after a step: the task's
    ``after_step`` is all that the after-step hooks do."""
    hooks = self._hooks._after_step  # pylint: disable=protected-access
    return not (hooks.entity_hooks or hooks.extra_hooks)

  def end_step_outside(self, last):
    """:meth:`end_step` for a driver that did the task's after-step work and
    scored the step itself (the batched backend advances many worlds'
    episodes in one call): records whether the episode ended. Only while
    :attr:`after_step_is_the_tasks`."""
    self._reset_next_step = bool(last)

  def end_step(self, physics_is_divergent):
    """The second half: after-step hooks, reward, discount and episode end,
    exactly as :meth:`step`; returns ``(reward, discount, last)``."""
    self._after_physics(physics_is_divergent)
    reward, discount, last = self._score(physics_is_divergent)
    self._reset_next_step = last
    return reward, discount, last

  @property
  def n_sub_steps(self):
    """Physics steps per control step."""
    return self._n_sub_steps

  @property
  def episode_ended(self):
    """True once the current episode has ended (the next step would reset)."""
    return self._reset_next_step

  def _single_call(self):
    self._physics.step(self._n_sub_steps)

  def _substep_loop(self, action):
    """composer's substep loop, after ``before_step`` has run."""
    for i in range(self._n_sub_steps):
      self._substep(action)
      if i < self._n_sub_steps - 1:
        self._observation_updater.update()

  def _advance_physics(self, advance):
    """Runs ``advance``; returns True if the physics diverged (and composer
    is set not to raise), as ``composer.Environment.step`` handles it."""
    try:
      advance()
    except control.PhysicsError as error:
      if self._raise_exception_on_physics_error:
        raise
      logging.warning(error)
      return True
    return False

  def _after_physics(self, physics_is_divergent):
    """The after-step hooks; a task that records unstable physics is told."""
    self._hooks.after_step(self._physics_proxy, self._random_state)
    if physics_is_divergent and hasattr(self._task, "physics_diverged"):
      self._task.physics_diverged()

  def _score(self, physics_is_divergent):
    """``(reward, discount, last)`` of the step, as ``composer.Environment.step``
    computes them (0, 0, True when the physics diverged)."""
    if physics_is_divergent:
      return 0.0, 0.0, True
    reward = self._task.get_reward(self._physics_proxy)
    discount = self._task.get_discount(self._physics_proxy)
    last = bool(self._task.should_terminate_episode(self._physics_proxy)
                or self._physics.time() >= self._time_limit)
    return reward, discount, last

  def _finish_step(self, physics_is_divergent):
    """After-step hooks, the last observation update, reward and step type,
    exactly as ``composer.Environment.step``."""
    self._after_physics(physics_is_divergent)
    self._observation_updater.update()
    reward, discount, terminating = self._score(physics_is_divergent)
    observation = self._observation_updater.get_observation()
    if not terminating:
      return dm_env.TimeStep(dm_env.StepType.MID, reward, discount, observation)
    self._reset_next_step = True
    return dm_env.TimeStep(dm_env.StepType.LAST, reward, discount, observation)
