"""Training frames/s over a whole run against the limit of the states that run visits.

``benchmarks/training_backend.py`` measures the training rate against the
physics limit at two ends of a run: calm states (fresh weights) and grasping
states (the shipped policy). A run passes from one to the other, and the
target is a ratio over the whole run. Here:

1. ``agents.train`` trains the default config (``--seed``, ``--frames``
   frames; leave the machine otherwise idle), keeping a snapshot of its
   weights every ``--snapshot-every`` iterations (``logging.snapshot_every``).
   Or ``--run DIR`` reads a run that kept snapshots (``DIR/snapshots/``,
   ``DIR/progress.csv``, ``DIR/config.yaml``): a whole recipe, say.
2. Each stretch of the run between two snapshots (the first from fresh
   weights) has its training rate, frames over the collection and update
   seconds of its iterations (``progress.csv``), and its limit: the physics
   calls that the policies at both its ends make (their inputs, the step's
   commands set: ``graspsuite.batched.recording``; stochastic, 16 worlds of
   the task, mount and objects of the stretch's curriculum stage, ``--record-steps``
   control steps each, a whole grasp phase by default), replayed on one core
   with raw MuJoCo (ten 2 ms steps from each input; the fastest of three
   replays) and times the cores, as ``training_backend.py`` does. Beside
   it, the limit of every core replaying the same calls at once (one
   process each, ``training_backend.raw_rate_at_once``): on a virtual
   machine two busy cores need not each run as fast as one alone
   (docs/performance.md, "What the loop around the physics call costs").
3. The whole run's limit is its frames over the time its stretches would
   take at their limits; the ratio is the run's rate over it; the same
   against the limit of the cores at once in the next two columns.
4. In place: the run times each worker's physics calls as they run
   (``logging.part_seconds``, ``part_seconds.csv``), so the limit of the
   same calls at the same moment is each worker's frames over its physics
   seconds, summed over the workers. The machine's speed drifts by 10-20 %
   between a stretch and its replay minutes later (docs/performance.md);
   this limit does not. It counts what the loop costs the calls themselves
   (the worlds in turn, both cores busy: a few percent) as physics.

    python benchmarks/whole_run.py [--frames 960000] [--seed 4] [--snapshot-every 30] [--output DIR] [key=value ...]
    python benchmarks/whole_run.py --run runs/recipe_s1

Config overrides after the options train a variant instead of the default
config (for example ``ppo.loss=torchrl``).
"""

from __future__ import annotations

import argparse
import csv
import os
import pathlib
import tempfile
import time

import numpy as np
import torch
from omegaconf import OmegaConf

from agents.training.agent import make_agent
from agents.training.config import load_config
from agents.training.curriculum import stages
from agents.training.log import PART_COLUMNS, read_progress
from agents.training.loop import train
from training_backend import raw_rate, raw_rate_at_once, record_states

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

FRAMES_PER_BATCH = 4000  # the default config's


def stage_of(config, frames):
  """The curriculum stage that trains the batch ending at ``frames``."""
  for stage in stages(config):
    if frames <= stage.end:
      return stage
  raise ValueError(f"frame {frames} lies beyond the run's {config.collector.total_frames}")


def snapshots_of(run):
  """{iteration: path} of a run's kept snapshots."""
  return {int(path.stem.split("_")[-1]): path
          for path in sorted((run / "snapshots").glob("iteration_*.pt"))}


def _part_rows(run):
  """The rows of a run's part_seconds.csv ([] without one)."""
  path = run / "part_seconds.csv"
  return read_progress(path) if path.exists() else []


def _part_seconds(parts):
  """{(iteration, worker): (frames, physics seconds)} of part_seconds.csv rows."""
  return {(int(r["iteration"]), int(r["worker"])): (int(r["frames"]), float(r["physics"]))
          for r in parts}


def print_parts(parts, rows):
  """Where the workers' batches went over the whole run, us a world-step: each
  part, the loop's own rest, and the learner's wait beyond the workers' mean
  batch (the hand-off: starting the batch, the slower worker, the copy).
  ``parts``: part_seconds.csv's rows; ``rows``: progress.csv's by iteration."""
  if not parts:
    return
  names = list(PART_COLUMNS[3:])
  totals = {name: sum(float(r[name]) for r in parts) for name in names}
  world_steps = sum(int(r["frames"]) for r in parts)  # one a frame, over the workers
  workers = len({r["worker"] for r in parts})
  iterations = {int(r["iteration"]) for r in parts}
  collect = sum(float(rows[k]["collect_seconds"]) for k in iterations)
  update = sum(float(rows[k]["update_seconds"]) for k in iterations)
  us = lambda seconds: 1e6 * seconds / world_steps  # noqa: E731
  inner = sum(totals[name] for name in names if name != "batch")
  text = ", ".join(f"{name} {us(totals[name]):.1f}" for name in names if name != "batch")
  print(f"a worker's world-step in place, us: {text}, the loop's rest "
        f"{us(totals['batch'] - inner):.1f}; its batch {us(totals['batch']):.1f}; the learner's "
        f"collection {us(collect * workers):.1f} (hand-off "
        f"{us(collect * workers - totals['batch']):.1f}), update {us(update * workers):.1f}")


def _in_place_limit(parts, first, end):
  """Frames/s of the workers' own physics calls over iterations first+1..end:
  each worker's frames over its physics seconds, summed (NaN without timings)."""
  workers = {}
  for (iteration, worker), (frames, physics) in parts.items():
    if first < iteration <= end:
      total = workers.setdefault(worker, [0, 0.0])
      total[0] += frames
      total[1] += physics
  if not workers:
    return float("nan")
  return sum(frames / physics for frames, physics in workers.values())


def analyse(run, config, record_steps, cores):
  """Prints the run's stretches against their limits (see the module docstring)."""
  with open(run / "progress.csv", newline="") as handle:
    rows = {int(r["iteration"]): r for r in csv.DictReader(handle)}
  snapshots = snapshots_of(run)
  last = max(rows)
  ends = [0] + [k for k in sorted(snapshots) if 0 < k <= last]
  if ends[-1] != last:
    raise SystemExit(f"{run}: no snapshot at the last iteration ({last}); "
                     f"snapshots at {sorted(snapshots)}")
  torch.manual_seed(int(config.seed))
  actors = {0: make_agent(config)[0]}  # fresh weights (the run's own are drawn likewise)
  seconds_per_state = {}  # (iteration, stage name): mean seconds of a state, one core; all at once

  def state_seconds(iteration, stage):
    key = (iteration, stage.name)
    if key not in seconds_per_state:
      if iteration not in actors:
        actors[iteration] = make_agent(config, str(snapshots[iteration]))[0]
      recording = record_states(stage.config, actors[iteration], record_steps)
      seconds_per_state[key] = np.array([1.0 / (cores * raw_rate(recording)),
                                         1.0 / raw_rate_at_once(recording)])
    return seconds_per_state[key]

  mounts = " -> ".join(dict.fromkeys(
      f"{s.name} ({s.config.env.task_kwargs.mount})" for s in stages(config, last * FRAMES_PER_BATCH)))
  print(f"{config.env.task}, {run.name}: {mounts}; seed {config.seed}, "
        f"{rows[last]['frames']} frames, {cores} cores")
  part_rows = _part_rows(run)
  parts = _part_seconds(part_rows)
  print("                                                                                    "
        "limit of the cores at once   in place")
  print("stretch (iterations)   stage        frames/s   limit   / limit   collection / limit   "
        "update share    limit  / it  collection / it   limit  / it  collection / it")
  # frames, collection s, update s, s at the limit (one core x cores; at once; in place)
  totals = np.zeros(6)

  def line(label, stage, frames, collect, update, limit, at_once, in_place):
    rate = frames / (collect + update)
    text = (f"{label:21s}  {stage:10s} {rate:9.0f} {limit:7.0f}   {rate / limit:6.2f}   "
            f"{frames / collect / limit:18.2f}   {update / (collect + update):12.2f}   "
            f"{at_once:6.0f}  {rate / at_once:4.2f}  {frames / collect / at_once:15.2f}")
    if np.isfinite(in_place):
      text += f"   {in_place:6.0f}  {rate / in_place:4.2f}  {frames / collect / in_place:15.2f}"
    print(text)

  for first, end in zip(ends, ends[1:]):
    stretch = [rows[k] for k in range(first + 1, end + 1) if k in rows]
    frames = int(rows[end]["frames"]) - (int(rows[first]["frames"]) if first in rows else 0)
    collect = sum(float(r["collect_seconds"]) for r in stretch)
    update = sum(float(r["update_seconds"]) for r in stretch)
    stage = stage_of(config, int(rows[end]["frames"]))
    # The limits of the states at both ends under the stretch's stage, pooled.
    limits = 1.0 / np.mean([state_seconds(first, stage), state_seconds(end, stage)], axis=0)
    in_place = _in_place_limit(parts, first, end)
    totals += (frames, collect, update, *(frames / limits), frames / in_place)
    line(f"{first:5d}-{end:<5d}", stage.name, frames, collect, update, *limits, in_place)
  line("whole run", "", *totals[:3], *(totals[0] / totals[3:]))
  print("(frames/s: collection and updates; the workers' start, the checkpoints and the "
        "selections excluded)")
  print_parts(part_rows, rows)


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--frames", type=int, default=960_000)
  parser.add_argument("--seed", type=int, default=4)
  parser.add_argument("--snapshot-every", type=int, default=30, help="iterations")
  parser.add_argument("--record-steps", type=int, default=400,
                      help="control steps of each recording (400: a whole grasp phase)")
  parser.add_argument("--output", default=None,
                      help="keep the run and its snapshots in this folder (default: a temporary one)")
  parser.add_argument("--run", default=None,
                      help="analyse this run folder (its snapshots) instead of training one")
  parser.add_argument("overrides", nargs="*", help="config overrides (key=value)")
  args = parser.parse_args()
  cores = os.cpu_count()
  if args.run:
    run = pathlib.Path(args.run)
    analyse(run, OmegaConf.load(run / "config.yaml"), args.record_steps, cores)
    return
  if args.frames % FRAMES_PER_BATCH or args.frames < FRAMES_PER_BATCH * args.snapshot_every:
    parser.error(f"--frames must be a multiple of {FRAMES_PER_BATCH} and at least one stretch")
  with tempfile.TemporaryDirectory() as name:
    run = pathlib.Path(args.output or name) / "run"
    config = load_config(overrides=[
        f"seed={args.seed}", f"collector.total_frames={args.frames}",
        f"logging.output_dir={run}", "logging.tensorboard=false",
        f"logging.snapshot_every={args.snapshot_every}", "logging.part_seconds=true"]
        + args.overrides)
    start = time.perf_counter()
    train(config, progress=False)
    wall = time.perf_counter() - start
    last = args.frames // FRAMES_PER_BATCH
    if last not in snapshots_of(run):  # the run's end, when not on a snapshot's iteration
      (run / "snapshots").mkdir(exist_ok=True)
      (run / "snapshots" / f"iteration_{last:05d}.pt").write_bytes(
          (run / "checkpoint.pt").read_bytes())
    label = "default config" + "".join(f", {o}" for o in args.overrides)
    print(f"{label}: {wall:.0f} s from start to end")
    analyse(run, config, args.record_steps, cores)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
