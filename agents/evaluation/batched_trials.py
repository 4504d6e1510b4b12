"""Evaluation trials of one row run together on the batched backend.

:func:`agents.evaluation.protocol.run_trial` runs one trial on one composer
environment; here ``worlds`` trials of a row run at once on a
:class:`~graspsuite.batched.BatchedGraspEnvironment`, whose worlds are the
same composer environments with their physics advanced in one call and
their step state read in one compiled call. Trial ``seed`` seeds its world's
random state before the world's reset, as ``run_trial`` seeds its
environment; the policy acts on each world's observation alone (one forward
pass a world, as ``run_trial`` calls it). So each trial's record is the one
``run_trial`` gives for the same seed, field for field
(``tests/test_batched_trials.py``), at a fraction of the time.

Once the row's seeds are all handed out, the worlds that finish wait in
padding episodes (held still, their records dropped) until the last trial
ends: a batch of ``worlds`` steps as one.
"""

from __future__ import annotations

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
  """What one world records of its current trial."""

  def __init__(self, seed, world, env):
    self.seed = seed
    self.actions, self.stable_tests, self.states = [], [], []
    physics, random_state = env.physics, env.random_state
    observables = env.task.observables
    self.read = [observables[f"privileged/{key}"].observation_callable(physics, random_state)
                 for key in BEHAVIOUR_INPUTS]
    self.world = world


class BatchedTrials:
  """Runs trials of one row on ``worlds`` worlds stepped together.

  Args:
    policy: a trained policy (:class:`~agents.evaluation.policies.TrainedPolicy`:
      its ``act_flat`` acts on one world's flat observation).
    row: a task of Table I (or any grasp task).
    worlds: worlds stepped together.
    prop: the object (default: the task kwargs').
    task_kwargs: as the evaluation's.
    physics_threads: threads for the physics (1 in an evaluation worker).
  """

  def __init__(self, policy, row, worlds, prop=None, task_kwargs=None, physics_threads=1):
    self._policy = policy
    self.row, self.prop = row, prop
    self._env = BatchedGraspEnvironment(row, int(worlds), seed=0,
                                        task_kwargs=evaluation_kwargs(task_kwargs, prop),
                                        physics_threads=physics_threads)

  @property
  def num_worlds(self):
    return self._env.num_worlds

  def run(self, seeds):
    """The records of the trials ``seeds`` (in their order), as ``run_trial``'s."""
    seeds = [int(s) for s in seeds]
    env = self._env
    composers = env.environments
    n = env.num_worlds
    queue = list(reversed(range(len(seeds))))  # indices into seeds, popped from the end
    records = [None] * len(seeds)
    running = [None] * n  # (index into seeds, _Trial) or None for a padding episode

    def start(i):
      if queue:
        k = queue.pop()
        composers[i].random_state.seed(seeds[k])
        running[i] = k
      else:
        running[i] = None
      self._policy.reset()

    for i in range(n):
      start(i)
    observation = env.reset()
    trials = [_Trial(seeds[k], i, composers[i]) if k is not None else None
              for i, k in enumerate(running)]
    actions = np.zeros((n, 6))
    while any(k is not None for k in running):
      in_grasp = np.zeros(n, dtype=bool)
      for i in range(n):
        trial = trials[i]
        if trial is None:
          actions[i] = 0.0  # a padding episode: the hand holds still
          continue
        actions[i] = self._policy.act_flat(observation[i])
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
            records[running[i]] = self._record(trials[i], composers[i])
          start(i)
        observation = env.reset(step.last)
        for i in ended:
          trials[i] = (_Trial(seeds[running[i]], i, composers[i])
                       if running[i] is not None else None)
        if not queue and all(k is None for k in running):
          break
    return records

  def _record(self, trial, composer):
    return trial_record(self.row, self.prop, trial.seed, composer.task, trial.actions,
                        trial.stable_tests, trial.states)
