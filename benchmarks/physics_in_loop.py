"""What a worker's loop around the physics call could cost the call, each part alone.

The physics limit (docs/performance.md) replays each world's recorded
physics-call inputs in a row, on one core, the other core idle. A collector
worker instead steps its 16 worlds in turn, one call a control step, does
other work between calls (the policy, the state readers, Python) and runs
beside a second worker on the other core. This replays the same recorded
inputs (the floating stage of the default config under ``--checkpoint``,
acting stochastically) in each of those ways and prints each against the
limit's order, in ``--rounds`` rounds that run every case once:

- in turn: the calls of a control step, every world once, then the next;
  also with the worlds of one object (one compiled model) one after the other;
- in turn, with work between the calls: a Python loop of 2 ms, a read of
  1, 4 or 16 MB (the data caches emptied of the worlds' data), the policy's
  forward pass on 16 observations;
- in a row on both cores at once: two processes, each its own copy.

Each case prints its fastest round against the fastest replay in a row, and
the median (and range) of each round's time against the same round's replay
in a row: the machine's speed drifts between rounds by more than most of
these effects (docs/performance.md).

    python benchmarks/physics_in_loop.py [--checkpoint PATH] [--record-steps 150] [--rounds 10]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.config import load_config
from agents.training.curriculum import stages
from agents.training.sampling_policy import SamplingPolicy
from graspsuite.batched.recording import STATE, recorded_calls, replay
from graspsuite.tasks.grasp import POLICY_OBSERVATION_SIZE
from replay_order import steps_in_turn
from training_backend import record_states, replay_on_cores

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

SUBSTEPS = 10


def calls_in_turn(recording, by_model=False):
  """[[(model, data, state)]]: one list a control step, every world whose
  recorded episode is that long once (an episode that ended sooner drops out);
  in the worlds' order, or with ``by_model`` the worlds of one compiled model
  (one object) one after the other."""
  pairs = [(model, mujoco.MjData(model), states) for model, states in recording]
  if by_model:
    names = [model.names for model, _ in recording]  # one object's worlds share their names
    order = sorted(range(len(pairs)), key=lambda i: names.index(names[i]))
    pairs = [pairs[i] for i in order]
  return steps_in_turn(pairs)


def physics_seconds(calls, between):
  """Seconds in the physics calls alone, ``between()`` run before each."""
  total = 0.0
  for call in calls:
    between()
    start = time.perf_counter()
    for model, data, state in call:
      mujoco.mj_setState(model, data, state, STATE)
      mujoco.mj_step(model, data, SUBSTEPS)
    total += time.perf_counter() - start
  return total


def python_loop(seconds):
  def run():
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
      pass
  return run


def memory_read(megabytes):
  array = np.ones(megabytes * (1 << 20) // 8)
  return lambda: array.sum()


def policy_forward(actor, worlds=16):
  policy = SamplingPolicy(actor)
  batch = TensorDict({"observation": torch.randn(worlds, POLICY_OBSERVATION_SIZE)},
                     batch_size=[worlds])
  def run():
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
      policy(batch)
  return run


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--checkpoint", default=str(SHIPPED_CHECKPOINT))
  parser.add_argument("--record-steps", type=int, default=150)
  parser.add_argument("--rounds", type=int, default=10)
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = {stage.name: stage for stage in stages(load_config())}["floating"].config
  actor, _ = make_agent(config, args.checkpoint)
  recording = record_states(config, actor, args.record_steps)
  calls = calls_in_turn(recording)
  grouped = calls_in_turn(recording, by_model=True)
  count = recorded_calls(recording)
  between = {"nothing": lambda: None, "a Python loop of 2 ms": python_loop(0.002),
             "a read of 1 MB": memory_read(1), "a read of 4 MB": memory_read(4),
             "a read of 16 MB": memory_read(16), "the policy's forward pass": policy_forward(actor)}
  cores = sorted(os.sched_getaffinity(0))[:2]
  times = {"row": [], "both": [], "grouped": [], **{name: [] for name in between}}
  for _ in range(args.rounds):
    times["row"].append(replay(recording, SUBSTEPS))
    if len(cores) == 2:
      times["both"].append(max(replay_on_cores(recording, cores)))
    for name, run in between.items():
      times[name].append(physics_seconds(calls, run))
    times["grouped"].append(physics_seconds(grouped, lambda: None))
  row = np.array(times["row"])
  print(f"floating stage, 16 worlds, {count} recorded physics calls "
        f"({args.record_steps} steps a world), {SUBSTEPS} substeps; {args.rounds} rounds, each "
        f"case once a round; its ratio to the same round's replay in a row (the machine's speed "
        f"drifts between rounds)")
  print(f"{'replay':55s} us a call (fastest, / in a row's)   a round / its in a row: "
        f"median (range)")
  print(f"{'in a row, one core (the limit)':55s} {1e6 * row.min() / count:9.1f}")
  labels = {"both": "in a row, both cores at once (the slower)",
            "grouped": "in turn, one object after the other, nothing between",
            **{name: f"in turn, {name} between calls" for name in between}}
  for key in ("both", *between, "grouped"):
    if not times[key]:
      continue
    seconds = np.array(times[key])
    ratio = seconds / row
    print(f"{labels[key]:55s} {1e6 * seconds.min() / count:9.1f} ({seconds.min() / row.min():.3f})"
          f"                      {np.median(ratio):.3f} ({ratio.min():.3f}-{ratio.max():.3f})")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
