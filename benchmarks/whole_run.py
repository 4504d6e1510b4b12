"""Training frames/s over a whole run against the limit of the states that run visits.

``benchmarks/training_backend.py`` measures the training rate against the
physics limit at two ends of a run: calm states (fresh weights) and grasping
states (the shipped policy). A run passes from one to the other, and the
target is a ratio over the whole run. Here:

1. ``agents.train`` trains the default config (``--seed``, ``--frames``
   frames; leave the machine otherwise idle) and a copy of its weights is
   kept every ``--snapshot-every`` iterations.
2. Each stretch of the run between two snapshots (the first from the fresh
   weights) has its training rate, frames over the collection and update
   seconds of its iterations (``progress.csv``), and its limit: the physics
   states that the policies at both its ends visit (stochastic, 16 worlds of
   the training task, ``--record-steps`` control steps each), replayed on
   one core with raw MuJoCo (ten 2 ms steps from each state) and times the
   cores, as ``training_backend.py`` does.
3. The whole run's limit is its frames over the time its stretches would
   take at their limits; the ratio is the run's rate over it.

    python benchmarks/whole_run.py [--frames 960000] [--seed 4] [--snapshot-every 30] [--output DIR] [key=value ...]

Config overrides after the options train a variant instead of the default
config (for example ``ppo.loss=torchrl``).
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import shutil
import tempfile
import time

import numpy as np
import torch

import agents.training.loop as ppo_module
from agents.training.agent import make_agent
from agents.training.config import load_config
from agents.training.loop import train
from training_backend import raw_rate, record_states

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

FRAMES_PER_BATCH = 4000  # the default config's


def train_with_snapshots(config, folder, every):
  """Trains ``config``; {iteration: checkpoint copy} every ``every`` iterations and at the end."""
  snapshots = {}
  save = ppo_module.save_checkpoint

  def save_and_keep(path, state):
    save(path, state)
    copy = folder / f"iteration_{state['iteration']:05d}.pt"
    shutil.copy(path, copy)
    snapshots[state["iteration"]] = copy

  ppo_module.save_checkpoint = save_and_keep
  try:
    train(config, progress=False)
  finally:
    ppo_module.save_checkpoint = save
  return snapshots


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--frames", type=int, default=960_000)
  parser.add_argument("--seed", type=int, default=4)
  parser.add_argument("--snapshot-every", type=int, default=30, help="iterations")
  parser.add_argument("--record-steps", type=int, default=150)
  parser.add_argument("--output", default=None,
                      help="keep the run and its snapshots in this folder (default: a temporary one)")
  parser.add_argument("overrides", nargs="*", help="config overrides (key=value)")
  args = parser.parse_args()
  if args.frames % FRAMES_PER_BATCH or args.frames < FRAMES_PER_BATCH * args.snapshot_every:
    parser.error(f"--frames must be a multiple of {FRAMES_PER_BATCH} and at least one stretch")
  cores = os.cpu_count()
  with tempfile.TemporaryDirectory() as name:
    folder = pathlib.Path(args.output or name)
    folder.mkdir(parents=True, exist_ok=True)
    config = load_config(overrides=[
        f"seed={args.seed}", f"collector.total_frames={args.frames}",
        f"logging.output_dir={folder / 'run'}", "logging.tensorboard=false",
        f"logging.checkpoint_every={args.snapshot_every}"] + args.overrides)
    start = time.perf_counter()
    snapshots = train_with_snapshots(config, folder, args.snapshot_every)
    wall = time.perf_counter() - start
    with open(folder / "run" / "progress.csv", newline="") as handle:
      rows = list(csv.DictReader(handle))
    torch.manual_seed(args.seed)
    policies = {0: make_agent(config)[0]}  # fresh weights (the run's own are drawn likewise)
    policies.update({k: make_agent(config, str(path))[0] for k, path in snapshots.items()})
    seconds_per_state = {}
    for iteration, actor in sorted(policies.items()):
      model, states = record_states(config, actor, args.record_steps)
      seconds_per_state[iteration] = 1.0 / raw_rate(model, states)
  ends = sorted(policies)
  label = "default config" + "".join(f", {o}" for o in args.overrides)
  print(f"{config.env.task} ({config.env.task_kwargs.mount}), {label}, seed {args.seed}, "
        f"{args.frames} frames, {cores} cores; {wall:.0f} s from start to end")
  print("stretch (iterations)   frames/s   limit   / limit   collection / limit   update share")
  totals = np.zeros(4)  # frames, collection s, update s, s at the limit

  def line(label, frames, collect, update, limit):
    rate = frames / (collect + update)
    print(f"{label:21s} {rate:9.0f} {limit:7.0f}   {rate / limit:6.2f}   "
          f"{frames / collect / limit:18.2f}   {update / (collect + update):12.2f}")

  for first, last in zip(ends, ends[1:]):
    stretch = [r for r in rows if first < int(r["iteration"]) <= last]
    frames = int(stretch[-1]["frames"]) - first * FRAMES_PER_BATCH
    collect = sum(float(r["collect_seconds"]) for r in stretch)
    update = sum(float(r["update_seconds"]) for r in stretch)
    # The limit of the states at both ends, pooled: the mean time of a state.
    limit = cores / np.mean([seconds_per_state[first], seconds_per_state[last]])
    totals += (frames, collect, update, frames / limit)
    line(f"{first:5d}-{last:<5d}", frames, collect, update, limit)
  line("whole run", *totals[:3], totals[0] / totals[3])
  print("(frames/s: collection and updates; the workers' start and the checkpoints excluded)")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
