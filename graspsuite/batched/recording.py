"""A batched run's physics calls, recorded so that raw MuJoCo can replay them.

The physics limit of docs/performance.md is raw MuJoCo doing a run's own
physics: the states a run visits, each advanced by one control step's
substeps of ``mj_step`` on one core. Which state is recorded matters. The
state after a step still holds the commands that step consumed; the physics
call of the next step starts from it with the new commands and pushes of
the before-step half (the policy's next action, drawn afresh), and costs
more to step: on the shipped policy a replay of the states after the steps
takes 0.80-0.91 of the time of the same steps' own inputs, by stage of the
recipe (``python benchmarks/limit_states.py``, docs/performance.md).

:class:`PhysicsCallRecorder` is therefore called between the before-step
half and the physics call (``BatchedGraspEnvironment.step``'s
``before_physics``) and takes every world's integration state there
(:data:`STATE`: time, positions, velocities, activations, the solver's warm
start, controls, applied forces, mocap poses). Replaying one (``mj_setState``,
then the substeps of ``mj_step``) gives the physics call's own result bit for
bit (``tests/test_recording.py``). A world's states are kept with a copy of
its model as it was in that episode, since a randomised world changes its
model at each reset (:mod:`graspsuite.tasks.randomization`).
"""

from __future__ import annotations

import copy
import time

import mujoco
import numpy as np

# Everything mj_step reads of an mjData besides what it recomputes.
STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class PhysicsCallRecorder:
  """Records the input of every physics call of ``env`` (a
  :class:`~graspsuite.batched.environment.BatchedGraspEnvironment`); pass it
  as ``env.step(actions, before_physics=recorder)``.

  A world's episode starts a new segment, with a copy of its model, at its
  first physics call (the simulation time no longer grows).
  """

  def __init__(self, env):
    self._env = env
    self._segments = [[] for _ in range(env.num_worlds)]  # per world: [(model, [states])]
    self._last_time = np.full(env.num_worlds, np.inf)

  def __call__(self):
    for i, world in enumerate(self._env.environments):
      model, data = world.physics.model.ptr, world.physics.data.ptr
      if not data.time > self._last_time[i]:  # a new episode (or the first call)
        self._segments[i].append((copy.copy(model), []))
      self._last_time[i] = data.time
      state = np.empty(mujoco.mj_stateSize(model, STATE))
      mujoco.mj_getState(model, data, state, STATE)
      self._segments[i][-1][1].append(state)

  def recording(self):
    """[(model, states)]: one pair per world and episode, in world order, each
    ``states`` an (n, size) array of that episode's physics-call inputs."""
    return [(model, np.array(states)) for segments in self._segments
            for model, states in segments if states]


def recorded_calls(recording):
  """How many physics calls a :meth:`PhysicsCallRecorder.recording` holds."""
  return sum(len(states) for _, states in recording)


def replay(recording, substeps):
  """Each recorded state's step (``substeps`` of ``mj_step``) on one core, one
  pair after the other; returns the seconds it took."""
  pairs = [(model, mujoco.MjData(model), states) for model, states in recording]
  start = time.perf_counter()
  for model, data, states in pairs:
    for state in states:
      mujoco.mj_setState(model, data, state, STATE)
      mujoco.mj_step(model, data, substeps)
  return time.perf_counter() - start
