"""Environment overhead: composer control steps/s over raw mujoco.mj_step.

For every registered task and both mounts: control steps per second of the
composer environment with uniform random actions (resetting at episode ends),
divided by control steps per second of raw ``mujoco.mj_step`` on the same
compiled model (10 physics substeps per control step, one ``mj_step`` call),
measured in this one run. The raw rate is timed from the very states the
environment run visited (each recorded with ``mj_getState`` once the
control step's actions are written, the recording counted against the
environment), so both sides simulate the same
contacts. For reference, dm_control's own ``lift_brick_features``
manipulation task reaches about 0.72 on this machine.

    python benchmarks/env_overhead.py [--steps 1500] [--mounts arm floating]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from graspsuite import suite


_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def measure(task, mount, steps):
  env = suite.load("grasp", task, seed=0, task_kwargs={"mount": mount})
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  actions = rng.uniform(spec.minimum, spec.maximum, size=(steps, spec.shape[0]))
  env.reset()  # compiles the model
  model, data = env.physics.model.ptr, env.physics.data.ptr
  states = np.empty((steps, mujoco.mj_stateSize(model, _STATE)))
  recorder = _StateRecorder(states)
  # Recording (one mj_getState per control step) is counted against the env.
  env.add_extra_hook("before_step", recorder)
  start = time.perf_counter()
  for action in actions:
    if env.step(action).last():
      env.reset()
  env_rate = steps / (time.perf_counter() - start)
  substeps = int(round(env.control_timestep() / model.opt.timestep))
  elapsed = 0.0
  for state in states[:recorder.count]:
    mujoco.mj_setState(model, data, state, _STATE)
    start = time.perf_counter()
    mujoco.mj_step(model, data, substeps)
    elapsed += time.perf_counter() - start
  return env_rate, recorder.count / elapsed


class _StateRecorder:
  """Extra ``before_step`` hook (runs after the task's): records the state the
  control step's physics starts from."""

  def __init__(self, states):
    self._states = states
    self.count = 0

  def __call__(self, physics, action, random_state):
    del action, random_state  # Unused.
    if self.count < len(self._states):
      mujoco.mj_getState(physics.model.ptr, physics.data.ptr, self._states[self.count], _STATE)
      self.count += 1


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--steps", type=int, default=1500)
  parser.add_argument("--mounts", nargs="*", default=["arm", "floating"])
  args = parser.parse_args()
  print(f"{'task':22s} {'mount':9s} {'env steps/s':>12s} {'raw steps/s':>12s} {'ratio':>6s}")
  for mount in args.mounts:
    for _, task in suite.ALL_TASKS:
      env_rate, raw_rate = measure(task, mount, args.steps)
      print(f"{task:22s} {mount:9s} {env_rate:12.0f} {raw_rate:12.0f} {env_rate / raw_rate:6.2f}")


if __name__ == "__main__":
  main()
