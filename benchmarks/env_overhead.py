"""Environment overhead: composer control steps/s over raw mujoco.mj_step.

For every registered task and both mounts: control steps per second of the
composer environment with uniform random actions (resetting at episode ends),
divided by control steps per second of raw ``mujoco.mj_step`` on the same
compiled model and state (10 physics substeps per control step), measured in
this one run. For reference, dm_control's own ``lift_brick_features``
manipulation task reaches about 0.72 on this machine.

    python benchmarks/env_overhead.py [--steps 1500] [--mounts arm floating]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from graspsuite import suite


def measure(task, mount, steps):
  env = suite.load("grasp", task, seed=0, task_kwargs={"mount": mount})
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  actions = rng.uniform(spec.minimum, spec.maximum, size=(steps, spec.shape[0]))
  env.reset()
  start = time.perf_counter()
  for action in actions:
    if env.step(action).last():
      env.reset()
  env_rate = steps / (time.perf_counter() - start)
  env.reset()
  model, data = env.physics.model.ptr, env.physics.data.ptr
  substeps = int(round(env.control_timestep() / model.opt.timestep))
  start = time.perf_counter()
  for _ in range(steps):
    for _ in range(substeps):
      mujoco.mj_step(model, data)
  raw_rate = steps / (time.perf_counter() - start)
  return env_rate, raw_rate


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
