"""N grasp worlds whose physics runs together, outside the GIL.

:class:`BatchedGraspEnvironment` drives the same composer environments as
:class:`~graspsuite.batched.sequential.SequentialWorlds`, with the same task
code, in the same order per world; only the physics call changes. A control
step is

1. every world's before-step half (:meth:`GraspEnvironment.begin_step`: the
   task's action handling, IK, set-points and pushes),
2. one call that advances every world's physics by its ten substeps on
   numba's threads, holding no Python lock
   (:class:`~graspsuite.batched.physics.MultiWorldStepper`),
3. every world's measurements in one compiled call
   (:meth:`BatchStateReader.measure <graspsuite.tasks.batch_state.BatchStateReader.measure>`),
   every world's after-step half (:meth:`GraspEnvironment.end_step`: phases,
   safety, reward, episode end, reading those measurements) and every
   world's policy observation in one more call
   (:meth:`~graspsuite.tasks.batch_state.BatchStateReader.perceive`).

So the physics of all worlds spreads over the cores while the task code stays
the one definition, shared with the composer tasks; the transitions equal
those of the composer environments bit for bit (``tests/test_batched.py``).
Composer's observation buffers are skipped: the observation is read from the
task directly.
"""

from __future__ import annotations

import numpy as np

from graspsuite.batched.physics import MultiWorldStepper
from graspsuite.batched.worlds import ComposerWorlds
from graspsuite.tasks.batch_state import BatchStateReader


class BatchedGraspEnvironment(ComposerWorlds):
  """N worlds of one grasp task stepped together (see the module docstring).

  Args:
    task, num_worlds, seed, task_kwargs: as :class:`ComposerWorlds`.
    physics_threads: threads for the physics (default: one per core).
  """

  def __init__(self, task="train", num_worlds=1, seed=0, task_kwargs=None, physics_threads=None):
    super().__init__(task, num_worlds, seed, task_kwargs)
    if self._envs[0].substep_hooks_needed:
      raise ValueError("these worlds act between physics substeps (breakaway=True), which a "
                       "single physics call per control step cannot do: use the composer "
                       "backend (SequentialWorlds, env.backend=composer)")
    self._physics_threads = physics_threads
    self._stepper = None
    self._reader = None
    self._stepped_datas = None

  def _after_reset(self, mask):
    # Composer keeps a world's physics across resets unless it recompiles
    # the model; rebuild the stepper only when some world's data changed.
    datas = [env.physics.data.ptr for env in self._envs]
    if self._stepped_datas is None or any(a is not b for a, b in zip(datas, self._stepped_datas)):
      models = [env.physics.model.ptr for env in self._envs]
      self._stepper = MultiWorldStepper(models, datas, self._envs[0].n_sub_steps,
                                        threads=self._physics_threads)
      self._reader = BatchStateReader(self.tasks, [env.physics for env in self._envs])
      self._stepped_datas = datas

  def step(self, actions):
    actions = self._check_actions(actions)
    envs = self._envs
    for env, action in zip(envs, actions):
      env.begin_step(action)
    diverged = self._stepper.advance()
    self._reader.measure()
    out = self._new_step()
    for i, env in enumerate(envs):
      reward, discount, last = env.end_step(bool(diverged[i]))
      self._record_world(out, i, reward, discount, last)
    out.observation[:] = self._reader.perceive()
    self._last_observation[:] = out.observation
    return out
