"""The state reader's cost a control step: 16 worlds of the cube alone against the floating stages' mix.

A worker's ``GroupedStateReader`` (``graspsuite/tasks/batch_state.py``)
reads every world's measurements and policy observation after the physics.
Here 16 worlds of ``grasp/train`` on the floating mount, held at a state
after ``--settle`` steps of the neutral action, are read ``--calls`` times
in a row, the fastest of three such runs: with the cube in every world, and
with the floating stages' objects (the default config's first stage's
``env.props``: eight cubes and two each of the four stand-ins). Prints the
reader's groups and µs a control step of all worlds and a world-step.

    python benchmarks/state_reader.py [--calls 3000] [--settle 50]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from agents.training.collectors import training_props, worker_props
from agents.training.config import load_config
from agents.training.curriculum import stages
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.tasks.batch_state import GroupedStateReader

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

WORLDS = 16


def _fastest(call, calls):
  call()
  best = np.inf
  for _ in range(3):
    start = time.perf_counter()
    for _ in range(calls):
      call()
    best = min(best, (time.perf_counter() - start) / calls)
  return best * 1e6


def measure(props, calls, settle):
  """(groups, measurements µs, observation µs) a control step of all worlds."""
  env = BatchedGraspEnvironment("train", WORLDS, seed=0, task_kwargs={"mount": "floating"},
                                props=props)
  env.reset()
  for _ in range(settle):
    out = env.step(np.zeros((WORLDS, 6)))
    if out.last.any():
      env.reset(out.last)
  reader = GroupedStateReader(env.tasks, [world.physics for world in env.environments])
  key_points = reader.measure().key_points
  return (len(reader.groups), _fastest(reader.measure, calls),
          _fastest(lambda: reader.perceive(key_points), calls))


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--calls", type=int, default=3000)
  parser.add_argument("--settle", type=int, default=50)
  args = parser.parse_args()
  floating = next(stage for stage in stages(load_config()) if stage.name == "floating").config
  mix = worker_props(training_props(floating), 0, WORLDS)
  print(f"{WORLDS} worlds of grasp/train (floating), {args.calls} calls, fastest of three; "
        "us a control step (a world-step)")
  print("objects                    groups   measurements        observation")
  for label, props in (("the cube alone", ["cube"] * WORLDS), ("the floating stages' mix", mix)):
    groups, measured, perceived = measure(props, args.calls, args.settle)
    print(f"{label:26s} {groups:6d}   {measured:6.1f} ({measured / WORLDS:5.1f})   "
          f"{perceived:6.1f} ({perceived / WORLDS:5.1f})", flush=True)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
