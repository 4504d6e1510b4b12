"""What domain randomisation costs a training worker: frames/s with and without it.

One worker's environment as training builds it (``BatchedGraspEnvironment``
of grasp/train, the default config's task kwargs and ``envs_per_worker``
worlds, one physics thread), stepped with uniform random actions and every
ended world reset, as the collector does. Three such environments run in
alternating blocks of ``--block`` steps, ``--repeats`` rounds, so that all
see the same drift of this shared machine:

- nominal: no randomisation;
- machinery: every factor of :mod:`graspsuite.tasks.randomization` drawn
  each episode, each at its nominal value (:data:`AT_NOMINAL`): the same
  physics as nominal, so its ratio is what drawing and applying the factors
  and the latency lines cost;
- randomised: every factor over a training-sized range (:data:`FACTORS`):
  the machinery and the varied worlds' own physics (heavier objects, other
  contacts, other episode lengths).

Printed: each one's median frames/s and the median (min-max) ratio to
nominal over the rounds. Collection is most of a training iteration, so the
training slowdown is at most the collection's.

    python benchmarks/randomization_cost.py [--mount arm] [--block 400] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from omegaconf import OmegaConf

from agents.training.config import load_config
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.tasks.randomization import FACTORS as ALL_FACTORS

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

# Every factor, with training-sized ranges (the sweep's are wider).
FACTORS = {"object_mass": [0.5, 2.0], "friction": [0.5, 1.5], "finger_torque": [0.8, 1.0],
           "push_force": [0.5, 1.5], "key_point_noise": [0.01, 0.04],
           "visible_key_points": [9, 13], "action_latency": [0, 2],
           "observation_latency": [0, 2], "object_size": [0.85, 1.15]}
# Every factor drawn at the value of the unvaried task.
AT_NOMINAL = {"object_mass": [1.0, 1.0], "friction": [1.0, 1.0], "finger_torque": [1.0, 1.0],
              "push_force": [1.0, 1.0], "key_point_noise": [0.02, 0.02],
              "visible_key_points": [13, 13], "action_latency": [0, 0],
              "observation_latency": [0, 0], "object_size": [1.0, 1.0]}


assert set(FACTORS) == set(AT_NOMINAL) == set(ALL_FACTORS), "a factor is left out"


def environment(mount, randomization):
  config = load_config()
  task_kwargs = dict(OmegaConf.to_container(config.env.task_kwargs), mount=mount)
  if randomization:
    task_kwargs["randomization"] = randomization
  worlds = int(config.collector.envs_per_worker)
  props = config.env.props
  props = None if props is None else [props[j % len(props)] for j in range(worlds)]
  env = BatchedGraspEnvironment(config.env.task, worlds, seed=0, task_kwargs=task_kwargs,
                                physics_threads=1, props=props)
  env.reset()
  return env


def run_block(env, steps, rng):
  """Frames/s of ``steps`` control steps of every world, ended worlds reset."""
  actions = rng.uniform(env.action_minimum, env.action_maximum,
                        size=(steps, env.num_worlds, len(env.action_minimum)))
  start = time.perf_counter()
  for step in range(steps):
    out = env.step(actions[step])
    if out.last.any():
      env.reset(out.last)
  return steps * env.num_worlds / (time.perf_counter() - start)


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--block", type=int, default=400, help="control steps a block (an episode)")
  parser.add_argument("--repeats", type=int, default=5)
  args = parser.parse_args()
  envs = {"nominal": environment(args.mount, None),
          "machinery": environment(args.mount, AT_NOMINAL),
          "randomised": environment(args.mount, FACTORS)}
  rng = np.random.default_rng(0)
  for env in envs.values():  # warm-up: kernels, caches
    run_block(env, 50, rng)
  rates = {name: [] for name in envs}
  for _ in range(args.repeats):
    for name, env in envs.items():
      rates[name].append(run_block(env, args.block, rng))
  worlds = envs["nominal"].num_worlds
  print(f"mount {args.mount}, {worlds} worlds, {args.repeats} rounds of {args.block} steps")
  print(f"{'':11s} {'frames/s':>9s}  ratio to nominal, median (min-max)")
  nominal = np.array(rates["nominal"])
  for name, values in rates.items():
    ratios = np.array(values) / nominal
    print(f"{name:11s} {np.median(values):9.0f}  {np.median(ratios):.3f} "
          f"({ratios.min():.3f}-{ratios.max():.3f})")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
