"""Soak: resident memory over many episodes and many training iterations.

    python benchmarks/soak.py [--episodes 2000] [--iterations 200] [--mount floating] [--backend batched]

(psutil, of the test extra, reads the memory and the worker processes.)

1. ``--episodes`` episodes of grasp/train with random actions in this one
   process (8 worlds stepped by ``--backend``); the resident set size (RSS)
   every ``--every-episodes`` episodes.
2. ``--iterations`` PPO iterations of ``python -m agents.train`` with its
   collector workers (the default config with small batches); the RSS of the
   trainer and of the trainer plus all its workers, sampled with psutil every
   ``--every-iterations`` iterations of its progress.csv.

Printed: each sample, and the growth from the end of the first tenth of the
run to its end, in per cent (flat within 5 % is the target).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import psutil

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

def rss_mib(pid):
  """Resident memory of ``pid`` in MiB (0 if it has gone)."""
  try:
    return psutil.Process(pid).memory_info().rss / 2**20
  except psutil.NoSuchProcess:
    return 0.0


def descendants(pid):
  """All live (not zombie) descendants of ``pid``."""
  found = []
  for child in psutil.Process(pid).children(recursive=True):
    try:
      if child.status() != psutil.STATUS_ZOMBIE:
        found.append(child.pid)
    except psutil.NoSuchProcess:
      pass
  return found


def growth(samples):
  """Per cent from the sample at the end of the first tenth to the last one."""
  first = samples[max(len(samples) // 10 - 1, 0)]
  return 100.0 * (samples[-1] - first) / first


def soak_episodes(episodes, every, mount, backend, worlds=8):
  from graspsuite.batched import BatchedGraspEnvironment, SequentialWorlds  # pylint: disable=import-outside-toplevel
  kind = BatchedGraspEnvironment if backend == "batched" else SequentialWorlds
  env = kind("train", worlds, seed=0, task_kwargs={"mount": mount})
  rng = np.random.default_rng(0)
  samples, steps, ended, start = [], 0, 0, time.perf_counter()
  print(f"episodes of grasp/train ({mount}), random actions, one process, {backend} backend, "
        f"{worlds} worlds")
  print("episodes  steps     RSS MiB")
  env.reset()
  next_sample = every
  while ended < episodes:
    out = env.step(rng.uniform(env.action_minimum, env.action_maximum, size=(worlds, 6)))
    steps += worlds
    if out.last.any():
      ended += int(out.last.sum())
      env.reset(out.last)
    if ended >= next_sample:
      samples.append(rss_mib(os.getpid()))
      print(f"{ended:8d}  {steps:8d}  {samples[-1]:8.1f}", flush=True)
      next_sample += every
  print(f"RSS growth, end of first tenth -> end: {growth(samples):+.1f} % "
        f"({time.perf_counter() - start:.0f} s)")
  return samples


def soak_training(iterations, every, mount):
  print(f"\nPPO iterations of agents.train ({mount}; 2 workers x 8 envs, 800 frames a batch)")
  print("iteration  trainer MiB  with workers MiB  processes")
  with tempfile.TemporaryDirectory() as out:
    frames = 800
    command = [sys.executable, "-m", "agents.train", "--no-progress",
               f"env.task_kwargs.mount={mount}", f"collector.frames_per_batch={frames}",
               f"collector.total_frames={frames * iterations}", "ppo.minibatch_size=400",
               "logging.tensorboard=false", "logging.checkpoint_every=50",
               f"logging.output_dir={out}"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env=dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl")))
    progress = pathlib.Path(out) / "progress.csv"
    trainer, total, next_sample, start = [], [], every, time.perf_counter()
    while process.poll() is None:
      time.sleep(0.5)
      done = max(len(progress.read_text().splitlines()) - 1, 0) if progress.exists() else 0
      if done >= next_sample:
        family = descendants(process.pid)
        trainer.append(rss_mib(process.pid))
        total.append(trainer[-1] + sum(rss_mib(p) for p in family))
        print(f"{done:9d}  {trainer[-1]:11.1f}  {total[-1]:16.1f}  {1 + len(family):9d}", flush=True)
        next_sample += every
    if process.returncode != 0:
      raise SystemExit(f"training exited with status {process.returncode}")
  print(f"RSS growth, end of first tenth -> end: trainer {growth(trainer):+.1f} %, "
        f"with workers {growth(total):+.1f} % ({time.perf_counter() - start:.0f} s)")
  return trainer, total


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--episodes", type=int, default=2000)
  parser.add_argument("--every-episodes", type=int, default=100)
  parser.add_argument("--iterations", type=int, default=200)
  parser.add_argument("--every-iterations", type=int, default=20)
  parser.add_argument("--mount", default="floating", choices=("arm", "floating"))
  parser.add_argument("--backend", default="batched", choices=("batched", "composer"),
                      help="how the episodes of step 1 are stepped (training uses batched)")
  args = parser.parse_args()
  if args.episodes:
    soak_episodes(args.episodes, args.every_episodes, args.mount, args.backend)
  if args.iterations:
    soak_training(args.iterations, args.every_iterations, args.mount)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
