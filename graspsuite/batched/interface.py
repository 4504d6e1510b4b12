"""What a batch of grasp worlds offers a learner: arrays in, arrays out.

Two implementations: :class:`~graspsuite.batched.sequential.SequentialWorlds`
(the composer environments stepped one after the other, the reference) and
:class:`~graspsuite.batched.environment.BatchedGraspEnvironment` (the same
environments, their physics advanced together without the GIL). Both give,
for the same seeds and actions, the same transitions bit for bit
(``tests/test_batched.py``). A GPU backend (MuJoCo Warp) would implement the
same :class:`GraspWorlds` protocol: ``reset(mask)`` and ``step(actions)`` over
``num_worlds`` rows.
"""

from __future__ import annotations

import typing

import numpy as np

from graspsuite.tasks.rewards import TERM_NAMES


class BatchStep(typing.NamedTuple):
  """One control step of every world; row ``i`` is world ``i``.

  observation: (N, 17) the paper's state (policy observation layout).
  reward: (N,) the weighted reward.
  discount: (N,) 0 where a failure ended the episode, else 1.
  last: (N,) True where the episode ended at this step (reset before stepping).
  reward_terms: (N, 6) the unweighted terms (:data:`TERM_NAMES` order).
  stable_grasp: (N,) True while the hand holds the object stably.
  physics_error: (N,) True where unstable physics ended the episode.
  """
  observation: np.ndarray
  reward: np.ndarray
  discount: np.ndarray
  last: np.ndarray
  reward_terms: np.ndarray
  stable_grasp: np.ndarray
  physics_error: np.ndarray

  @property
  def terminated(self):
    """Episodes that ended with discount 0 (a failure), as opposed to the time limit."""
    return self.last & (self.discount == 0.0)


def empty_step(num_worlds, observation_size):
  """A :class:`BatchStep` of fresh arrays to fill."""
  return BatchStep(np.zeros((num_worlds, observation_size)), np.zeros(num_worlds),
                   np.ones(num_worlds), np.zeros(num_worlds, dtype=bool),
                   np.zeros((num_worlds, len(TERM_NAMES))), np.zeros(num_worlds, dtype=bool),
                   np.zeros(num_worlds, dtype=bool))


class GraspWorlds(typing.Protocol):
  """N grasp worlds of one task, stepped together."""

  num_worlds: int
  observation_size: int

  def reset(self, mask=None) -> np.ndarray:
    """Starts new episodes where ``mask`` (N,) is True (everywhere by default);
    returns every world's current observation, (N, observation_size)."""

  def step(self, actions) -> BatchStep:
    """One control step of every world with ``actions`` (N, 6)."""
