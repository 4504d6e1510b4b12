"""N composer environments of one grasp task: construction, seeding and resets.

The base of both ways of stepping them (:mod:`graspsuite.batched.sequential`,
:mod:`graspsuite.batched.environment`). World ``i`` is
``graspsuite.suite.load("grasp", task, seed=seed + i, task_kwargs=...)``, so
its episodes are those of that single environment. ``props`` gives each
world its own object (a mixed training distribution); the rest of the task
kwargs are shared.
"""

from __future__ import annotations

import numpy as np

from graspsuite import suite
from graspsuite.batched.interface import empty_step
from graspsuite.tasks.grasp import POLICY_OBSERVATION_SIZE, flat_policy_observation
from graspsuite.tasks.grasp_world import ACTION_MAXIMUM, ACTION_MINIMUM


class ComposerWorlds:
  """``num_worlds`` grasp environments, reset by composer.

  Args:
    task: a task of ``graspsuite.suite.DOMAINS["grasp"]``.
    num_worlds: how many worlds.
    seed: world ``i`` is seeded with ``seed + i``.
    task_kwargs: as ``graspsuite.suite.load``.
    props: one prop name per world, replacing ``task_kwargs["prop"]`` world
      by world (default: every world has the task kwargs' prop).
  """

  action_minimum = ACTION_MINIMUM
  action_maximum = ACTION_MAXIMUM
  observation_size = POLICY_OBSERVATION_SIZE

  def __init__(self, task="train", num_worlds=1, seed=0, task_kwargs=None, props=None):
    if int(num_worlds) < 1:
      raise ValueError(f"num_worlds must be at least 1, got {num_worlds}")
    self._task_name = task
    self._task_kwargs = dict(task_kwargs or {})
    self._seed = int(seed)
    if props is not None:
      props = [str(prop) for prop in props]
      if len(props) != int(num_worlds):
        raise ValueError(f"props must name one prop per world ({num_worlds}), got {len(props)}")
    self._props = tuple(props) if props is not None else None
    self._envs = [suite.load("grasp", task, seed=self._seed + i,
                             task_kwargs=self._world_kwargs(i))
                  for i in range(int(num_worlds))]
    self._last_observation = np.zeros((len(self._envs), self.observation_size))

  def _world_kwargs(self, i):
    if self._props is None:
      return self._task_kwargs
    return dict(self._task_kwargs, prop=self._props[i])

  @property
  def props(self):
    """Each world's prop name."""
    return tuple(self._props or [self._task_kwargs.get("prop", "cube")] * len(self._envs))

  @property
  def num_worlds(self):
    return len(self._envs)

  @property
  def environments(self):
    """The composer environments, world by world (for inspection)."""
    return tuple(self._envs)

  @property
  def tasks(self):
    return tuple(env.task for env in self._envs)

  @property
  def seed(self):
    return self._seed

  def reset(self, mask=None):
    """New episodes where ``mask`` is True (all by default); every world's observation."""
    mask = np.ones(self.num_worlds, dtype=bool) if mask is None else np.asarray(mask, bool)
    if mask.shape != (self.num_worlds,):
      raise ValueError(f"reset mask must have shape ({self.num_worlds},), got {mask.shape}")
    for i in np.flatnonzero(mask):
      self._last_observation[i] = flat_policy_observation(self._envs[i].reset().observation)
    self._after_reset(mask)
    return self._last_observation.copy()

  def _after_reset(self, mask):
    """Hook for subclasses (the physics of a reset world may be new)."""

  def _check_actions(self, actions):
    """``actions`` as an (N, 6) float array, once every world has a running episode."""
    actions = np.asarray(actions, dtype=float)
    if actions.shape != (self.num_worlds, len(ACTION_MINIMUM)):
      raise ValueError(f"actions must have shape ({self.num_worlds}, {len(ACTION_MINIMUM)}), "
                       f"got {actions.shape}")
    for i, env in enumerate(self._envs):
      if env.episode_ended:  # also before a world's first reset
        raise RuntimeError(f"world {i} has no running episode (never reset, or its episode "
                           "ended): reset it before stepping")
    return actions

  def _new_step(self):
    return empty_step(self.num_worlds, self.observation_size)

  def _record_world(self, out, i, reward, discount, last):
    """Reward, episode end and task read-outs of world ``i`` after its step."""
    task = self._envs[i].task
    out.reward[i] = reward
    out.discount[i] = discount
    out.last[i] = last
    out.reward_terms[i] = task.reward_term_array
    out.stable_grasp[i] = task.stable_grasp_now
    out.physics_error[i] = last and task.physics_failed
