"""Evaluation trials of one row run together on the batched backend.

:func:`agents.evaluation.protocol.run_trial` runs one trial on one composer
environment; here ``worlds`` trials of a row run at once on a
:class:`~graspsuite.batched.BatchedGraspEnvironment`, whose worlds are the
same composer environments with their physics advanced in one call and
their step state read in one compiled call. Trial ``seed`` seeds its world's
random state before the world's reset, as ``run_trial`` seeds its
environment; the policy acts on each world's observation alone (one forward
pass a world, as ``run_trial`` calls it). A policy that reads privileged
state (its ``privileged_keys``: the scripted baseline) gets one copy a world,
reset at each trial's start, and acts on those observables read from the
world's physics after each step, the values the composer environment's
observation holds. So each trial's record is the one ``run_trial`` gives for
the same seed, field for field (``tests/test_batched_trials.py``), at a
fraction of the time.

Once the row's seeds are all handed out, the worlds that finish wait in
padding episodes (held still, their records dropped) until the last trial
ends: a batch of ``worlds`` steps as one.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from agents.evaluation.records import BEHAVIOUR_INPUTS, evaluation_kwargs, trial_record
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.tasks.grasp import GRASP_STEPS

# Worlds stepped together, at most: beyond 16 a worker's step grows with the
# worlds and nothing is gained (the training collectors' envs_per_worker).
MAX_WORLDS = 16


def worlds_for(trials, most=MAX_WORLDS):
  """Worlds for ``trials`` trials: as few rounds of at most ``most`` worlds as
  can be, spread evenly (20 trials: 2 rounds of 10, not 16 and then 4)."""
  if trials < 1:
    raise ValueError(f"trials must be at least 1, got {trials}")
  rounds = math.ceil(trials / most)
  return math.ceil(trials / rounds)


class _Trial:
  """What one world records of its current trial: trial ``index`` of the
  run's seeds, seeded ``seed``; its privileged readers (the records' and
  the policy's ``policy_keys``) are bound once the world has been reset for
  it."""

  def __init__(self, index, seed, policy_keys=()):
    self.index, self.seed = index, seed
    self.policy_keys = tuple(policy_keys)
    self.actions, self.stable_tests, self.states = [], [], []
    self.read = self.read_for_policy = None

  def bind(self, env):
    observables = env.task.observables

    def reader(key):
      return observables[f"privileged/{key}"].observation_callable(env.physics, env.random_state)

    self.read = [reader(key) for key in BEHAVIOUR_INPUTS]
    self.read_for_policy = {f"privileged/{key}": reader(key) for key in self.policy_keys}

  def policy_observation(self):
    """The privileged observation the policy reads, as the composer
    environment's timestep holds it."""
    return {key: read() for key, read in self.read_for_policy.items()}


class BatchedTrials:
  """Runs trials of one row on ``worlds`` worlds stepped together.

  Args:
    policy: a trained policy (:class:`~agents.evaluation.policies.TrainedPolicy`:
      its ``act_flat`` acts on one world's flat observation), or one that
      reads privileged observables (``privileged_keys``, called on a dict of
      them, reset per trial: :class:`~agents.evaluation.policies.ScriptedPolicy`).
    row: a task of Table I (or any grasp task).
    worlds: worlds stepped together.
    prop: the object (default: the task kwargs').
    task_kwargs: as the evaluation's.
    physics_threads: threads for the physics (1 in an evaluation worker).
  """

  def __init__(self, policy, row, worlds, prop=None, task_kwargs=None, physics_threads=1):
    self._policy = policy
    self._policy_keys = tuple(getattr(policy, "privileged_keys", ()))
    # A privileged policy keeps state through its trial (the scripted phases): one a world.
    self._world_policies = ([copy.deepcopy(policy) for _ in range(int(worlds))]
                            if self._policy_keys else None)
    self.row, self.prop = row, prop
    self._env = BatchedGraspEnvironment(row, int(worlds), seed=0,
                                        task_kwargs=evaluation_kwargs(task_kwargs, prop),
                                        physics_threads=physics_threads)

  def _act(self, i, trial, observation):
    if self._world_policies is None:
      return self._policy.act_flat(observation)
    return np.asarray(self._world_policies[i](trial.policy_observation()), dtype=float)

  def run(self, seeds):
    """The records of the trials ``seeds`` (in their order), as ``run_trial``'s."""
    seeds = [int(s) for s in seeds]
    env = self._env
    composers = env.environments
    n = env.num_worlds
    queue = list(reversed(range(len(seeds))))  # indices into seeds, popped from the end
    records = [None] * len(seeds)
    trials = [None] * n  # each world's _Trial, or None for a padding episode

    def start(i):
      """Seeds world ``i`` for the next trial (before its reset), if any is left."""
      trials[i] = None
      if queue:
        k = queue.pop()
        composers[i].random_state.seed(seeds[k])
        trials[i] = _Trial(k, seeds[k], self._policy_keys)
      (self._policy if self._world_policies is None else self._world_policies[i]).reset()

    def bind(worlds):
      for i in worlds:
        if trials[i] is not None:
          trials[i].bind(composers[i])

    for i in range(n):
      start(i)
    observation = env.reset()
    bind(range(n))
    actions = np.zeros((n, 6))
    while any(trial is not None for trial in trials):
      in_grasp = np.zeros(n, dtype=bool)
      for i in range(n):
        trial = trials[i]
        if trial is None:
          actions[i] = 0.0  # a padding episode: the hand holds still
          continue
        actions[i] = self._act(i, trial, observation[i])
        if len(trial.actions) < GRASP_STEPS:
          trial.actions.append(actions[i].copy())
        in_grasp[i] = composers[i].task.phase == "grasp"
      step = env.step(actions)
      observation = step.observation
      for i in np.flatnonzero(in_grasp):
        trial, composer = trials[i], composers[i]
        trial.stable_tests.append(composer.task.stable_grasp_measured(composer.physics))
        trial.states.append([np.array(read(), dtype=float) for read in trial.read])
      if step.last.any():
        ended = np.flatnonzero(step.last)
        for i in ended:
          if trials[i] is not None:
            records[trials[i].index] = self._record(trials[i], composers[i])
          start(i)
        observation = env.reset(step.last)
        bind(ended)
    return records

  def _record(self, trial, composer):
    return trial_record(self.row, self.prop, trial.seed, composer.task, trial.actions,
                        trial.stable_tests, trial.states)
