"""What a mixed training distribution costs a worker: cube-only worlds
against worlds holding different props, the batched backend, one process.

Two sets of ``--worlds`` worlds of the ``train`` task on the arm (as the
shipped policy's fine-tunes train), one physics thread, stepped by the
shipped policy (deterministic, so the hands reach and grasp): every world
with the cube, and the props of ``--props`` cycled over the worlds (the
``env.props`` of the default config, ``agents/configs/ppo_grasp.yaml``, by default).
The two run alternately, twice each. Prints, per world and control step,
the time of each part of ``BatchedGraspEnvironment.step`` and the ratio of
mixed to cube-only: the physics of other objects (the state reader reads
all of them in one call, :class:`~graspsuite.tasks.batch_state.BatchStateReader`,
as it reads cubes).

    python benchmarks/mixed_props.py [--worlds 16] [--steps 400] [--props cube cylinder ...]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.evaluation.policies import TrainedPolicy
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.batched.environment import STEP_PARTS

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

MIXED = ["cube", "cube", "cube", "cube", "cylinder", "can", "mustard_bottle", "wood_block"]
TASK_KWARGS = {"mount": "arm", "lift_probability": 1.0, "train_hold_steps": 250}


def run(worlds, actor, steps):
  """µs per world-step of each part over ``steps`` control steps (after 50 to warm up)."""
  observation = worlds.reset()
  parts = {}
  for t in range(steps + 50):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
      action = actor(TensorDict({"observation": torch.as_tensor(observation, dtype=torch.float32)},
                                batch_size=[worlds.num_worlds]))["action"].numpy()
    out = worlds.step(action.astype(np.float64), part_seconds=parts if t >= 50 else None)
    observation = out.observation
    if out.last.any():
      observation = worlds.reset(out.last)
  return {part: seconds / (steps * worlds.num_worlds) * 1e6 for part, seconds in parts.items()}


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--worlds", type=int, default=16)
  parser.add_argument("--steps", type=int, default=400)
  parser.add_argument("--props", nargs="+", default=MIXED)
  args = parser.parse_args()
  torch.set_num_threads(1)
  actor = TrainedPolicy().actor
  props = [args.props[i % len(args.props)] for i in range(args.worlds)]
  sets = {"cube only": BatchedGraspEnvironment("train", args.worlds, seed=0, task_kwargs=TASK_KWARGS,
                                               physics_threads=1),
          "mixed": BatchedGraspEnvironment("train", args.worlds, seed=0, task_kwargs=TASK_KWARGS,
                                           physics_threads=1, props=props)}
  timings = {name: [] for name in sets}
  for _ in range(2):
    for name, worlds in sets.items():
      timings[name].append(run(worlds, actor, args.steps))
  print(f"train (arm), {args.worlds} worlds, one physics thread, the shipped policy "
        f"(deterministic), {args.steps} control steps; mixed: {' '.join(props)}")
  print(f"{'part, us per world-step':26s}{'cube only, 2 runs':>20s}{'mixed, 2 runs':>20s}{'mixed / cube':>14s}")
  for part in STEP_PARTS + ("sum",):
    def values(name):
      return [sum(run_.values()) if part == "sum" else run_[part] for run_ in timings[name]]
    cube, mixed = values("cube only"), values("mixed")
    print(f"{part:26s}{cube[0]:10.1f}{cube[1]:10.1f}{mixed[0]:10.1f}{mixed[1]:10.1f}"
          f"{np.mean(mixed) / np.mean(cube):14.2f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
