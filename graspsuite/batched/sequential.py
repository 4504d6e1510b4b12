"""The reference batch: each composer environment's own ``step``, in turn."""

from __future__ import annotations

import numpy as np

from graspsuite.batched.worlds import ComposerWorlds
from graspsuite.tasks.grasp import POLICY_OBSERVATION_KEYS


class SequentialWorlds(ComposerWorlds):
  """N composer environments stepped one after the other (``env.step``)."""

  def step(self, actions):
    actions = self._check_actions(actions)
    out = self._new_step()
    for i, env in enumerate(self._envs):
      if env.episode_ended:
        raise RuntimeError(f"world {i}'s episode has ended: reset it before stepping")
      timestep = env.step(actions[i])
      observation = timestep.observation
      out.observation[i] = np.concatenate(
          [np.ravel(observation[key]) for key in POLICY_OBSERVATION_KEYS])
      self._record_world(out, i, timestep.reward, timestep.discount, timestep.last())
    self._last_observation[:] = out.observation
    return out
