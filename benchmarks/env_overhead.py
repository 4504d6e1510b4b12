"""Environment overhead: composer control steps/s over raw mujoco.mj_step.

For every registered task and both mounts: control steps per second of the
composer environment with uniform random actions (resetting at episode
ends), divided by control steps per second of raw ``mujoco.mj_step`` on the
same compiled model (10 physics substeps per control step, one ``mj_step``
call), measured in this one run. The raw rate is timed from the very states
the environment run visited (each recorded with ``mj_getState`` once the
control step's actions are written; the recording is counted against the
environment), so both sides simulate the same contacts. The last row per
mount, "(composer floor)", runs the same model under a task that does
nothing: what composer's own step machinery costs. For reference, the
throughput issue quotes 0.72 for dm_control's ``lift_brick_features``.

    python benchmarks/env_overhead.py [--steps 1500] [--mounts arm floating]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from dm_control import composer

from graspsuite import suite
from graspsuite.batched.recording import STATE
from graspsuite.environment import GraspEnvironment

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

_COMPOSER_FLOOR = "(composer floor)"


class _NullTask(composer.Task):
  """The grasp world's model with nothing on top: actions straight to ctrl,
  no IK, no reward, no observables. Its ratio is what composer's own step
  machinery leaves of the raw physics on this model (the ceiling for any
  task written on composer)."""

  substep_hooks_needed = False  # one mj_step call per control step, as the grasp tasks

  def __init__(self, world):
    self._world = world
    self.set_timesteps(control_timestep=world.control_timestep,
                       physics_timestep=world.physics_timestep)

  @property
  def root_entity(self):
    return self._world.root_entity

  def initialize_episode(self, physics, random_state):
    self._world.initialize_episode(physics, random_state)

  def before_step(self, physics, action, random_state):
    del action, random_state  # Unused: the servos hold the initial pose.

  def get_reward(self, physics):
    return 0.0


def _environment(task, mount):
  if task == _COMPOSER_FLOOR:
    world = suite.build_task("static", mount=mount)
    return GraspEnvironment(_NullTask(world), random_state=0,
                            strip_singleton_obs_buffer_dim=True)
  return suite.load("grasp", task, seed=0, task_kwargs={"mount": mount})


def measure(task, mount, steps):
  env = _environment(task, mount)
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  actions = rng.uniform(spec.minimum, spec.maximum, size=(steps, spec.shape[0]))
  env.reset()  # compiles the model
  model, data = env.physics.model.ptr, env.physics.data.ptr
  states = np.empty((steps, mujoco.mj_stateSize(model, STATE)))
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
    mujoco.mj_setState(model, data, state, STATE)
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
      mujoco.mj_getState(physics.model.ptr, physics.data.ptr, self._states[self.count], STATE)
      self.count += 1


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--steps", type=int, default=1500)
  parser.add_argument("--mounts", nargs="*", default=["arm", "floating"])
  args = parser.parse_args()
  print(f"{'task':22s} {'mount':9s} {'env steps/s':>12s} {'raw steps/s':>12s} {'ratio':>6s}")
  for mount in args.mounts:
    for task in [name for _, name in suite.ALL_TASKS] + [_COMPOSER_FLOOR]:
      env_rate, raw_rate = measure(task, mount, args.steps)
      print(f"{task:22s} {mount:9s} {env_rate:12.0f} {raw_rate:12.0f} {env_rate / raw_rate:6.2f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
