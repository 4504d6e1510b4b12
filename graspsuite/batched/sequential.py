"""The reference batch: each composer environment's own ``step``, in turn."""

from __future__ import annotations

from graspsuite.batched.worlds import ComposerWorlds
from graspsuite.tasks.grasp import flat_policy_observation


class SequentialWorlds(ComposerWorlds):
  """N composer environments stepped one after the other (``env.step``)."""

  def step(self, actions):
    actions = self._check_actions(actions)
    out = self._new_step()
    for i, env in enumerate(self._envs):
      timestep = env.step(actions[i])
      out.observation[i] = flat_policy_observation(timestep.observation)
      self._record_world(out, i, timestep.reward, timestep.discount, timestep.last())
    self._last_observation[:] = out.observation
    return out
