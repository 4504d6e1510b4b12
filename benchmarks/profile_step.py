"""Where a control step's time goes: cProfile over random-action steps.

    python benchmarks/profile_step.py [--task static] [--mount arm] [--steps 3000]

Prints control steps/s without and with the profiler, then the functions
with the most own time.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np

from graspsuite import suite


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--task", default="static")
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--steps", type=int, default=3000)
  args = parser.parse_args()
  env = suite.load("grasp", args.task, seed=0, task_kwargs={"mount": args.mount})
  spec = env.action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum, size=(args.steps, 6))

  def run():
    env.reset()
    for action in actions:
      if env.step(action).last():
        env.reset()

  start = time.perf_counter()
  run()
  print(f"{args.steps / (time.perf_counter() - start):.0f} control steps/s")
  profiler = cProfile.Profile()
  start = time.perf_counter()
  profiler.runcall(run)
  print(f"{args.steps / (time.perf_counter() - start):.0f} control steps/s under cProfile")
  pstats.Stats(profiler).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
  main()
