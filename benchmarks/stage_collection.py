"""Collection against the physics limit in each stage of the recipe, on a trained policy's states.

``benchmarks/whole_run.py`` reads a whole run; this reads one policy in the
states it visits in each curriculum stage of the default config (its mount,
objects and task kwargs), measured in one sitting:

1. States: ``--checkpoint``'s policy, stochastic as in training, on 16
   worlds of the stage's task and objects for ``--record-steps`` control
   steps (700: a whole training episode, the 8 s grasp phase, the lift and
   the 5 s hold); the input of every physics call (the step's commands set:
   ``graspsuite.batched.recording``).
2. The limit: those states replayed on one core with raw MuJoCo (ten 2 ms
   ``mj_step``s from each, the fastest of three replays) times the cores;
   also for the grasp phase's states alone (the first 400 steps of each
   world's episodes), which ``whole_run.py`` records.
3. Collection: frames/s of the stage's collector (the lean collector, its
   workers and worlds), the same policy, over ``--batches`` batches after
   the first; rounds alternate with the limit's replays.

    python benchmarks/stage_collection.py [--checkpoint PATH] [--stages contact floating arm final]
        [--record-steps 700] [--batches 4] [--rounds 2]
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import torch

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.config import load_config
from agents.training.curriculum import stages
from training_backend import collection_rate, raw_rate, record_states

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

GRASP_PHASE_STEPS = 400  # the 8 s grasp phase at 50 Hz


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--checkpoint", default=str(SHIPPED_CHECKPOINT))
  parser.add_argument("--stages", nargs="+", default=None,
                      help="stage names of the default config (default: all)")
  parser.add_argument("--record-steps", type=int, default=700)
  parser.add_argument("--batches", type=int, default=4)
  parser.add_argument("--rounds", type=int, default=2)
  args = parser.parse_args()
  torch.set_num_threads(1)
  cores = os.cpu_count()
  recipe = {stage.name: stage for stage in stages(load_config())}
  names = args.stages or list(recipe)
  unknown = [name for name in names if name not in recipe]
  if unknown:
    parser.error(f"unknown stages {unknown}; the default config's: {', '.join(recipe)}")
  print(f"policy {args.checkpoint}, {cores} cores, {args.record_steps} recorded steps a world")
  print("stage      mount     limit (grasp phase)   collection / limit (rounds)")
  for name in names:
    config = recipe[name].config
    torch.manual_seed(0)  # the recorded rollout's sampling noise
    actor, _ = make_agent(config, args.checkpoint)
    recording = record_states(config, actor, args.record_steps)
    grasp_phase = [(model, states[:GRASP_PHASE_STEPS]) for model, states in recording]
    raws, grasp_raws, rates = [raw_rate(recording)], [raw_rate(grasp_phase)], []
    for _ in range(args.rounds):
      rates.append(collection_rate(config, actor, args.batches))
      raws.append(raw_rate(recording))
      grasp_raws.append(raw_rate(grasp_phase))
    limit, grasp_limit = cores * max(raws), cores * max(grasp_raws)
    print(f"{name:10s} {config.env.task_kwargs.mount:8s} {limit:6.0f} ({grasp_limit:6.0f})"
          f"         {np.mean(rates):6.0f} / {limit:.0f} = {np.mean(rates) / limit:.2f}"
          f" ({' '.join(f'{r / limit:.2f}' for r in rates)})", flush=True)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
