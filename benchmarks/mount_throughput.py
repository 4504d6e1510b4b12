"""Arm versus floating mount: control steps per second of the GraspWorld.

For each mount: the composer environment with random actions, and raw
``mujoco.mj_step`` on the same compiled model (10 substeps per control step),
measured in this one run. Prints steps/s and the ratios.

    python benchmarks/mount_throughput.py [--steps 2000]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from dm_control import composer

from graspsuite.tasks.grasp_world import GraspWorld


def measure(mount, steps):
  task = GraspWorld(mount=mount)
  env = composer.Environment(task, random_state=0, strip_singleton_obs_buffer_dim=True)
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  actions = rng.uniform(spec.minimum, spec.maximum, size=(steps, spec.shape[0]))
  env.reset()
  start = time.perf_counter()
  for i, action in enumerate(actions):
    if env.step(action).last() or i % 400 == 399:
      env.reset()
  env_rate = steps / (time.perf_counter() - start)
  model, data = env.physics.model.ptr, env.physics.data.ptr
  substeps = int(round(task.control_timestep / task.physics_timestep))
  start = time.perf_counter()
  for _ in range(steps):
    for _ in range(substeps):
      mujoco.mj_step(model, data)
  raw_rate = steps / (time.perf_counter() - start)
  return env_rate, raw_rate


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--steps", type=int, default=2000)
  args = parser.parse_args()
  rates = {mount: measure(mount, args.steps) for mount in ("arm", "floating")}
  for mount, (env_rate, raw_rate) in rates.items():
    print(f"{mount:9s} env {env_rate:8.0f} steps/s   raw mj_step {raw_rate:8.0f} steps/s"
          f"   env/raw {env_rate / raw_rate:.2f}")
  print(f"floating / arm (env): {rates['floating'][0] / rates['arm'][0]:.2f}")


if __name__ == "__main__":
  main()
