"""Collection throughput on this machine, with the real policy network.

Measured in one run, on grasp/train (arm mount unless --mount floating):

* raw: one environment stepped in a plain Python loop with random actions
  (the composer environment, no TorchRL);
* single: TorchRL ``Collector`` over one environment;
* parallel: TorchRL's default scale-out, one ``Collector`` over ``ParallelEnv(2)``;
* multisync: ``MultiSyncCollector`` with two worker processes, one env each;
* multisync x4 / x8 / x16: the same with 4, 8 or 16 environments stepped
  together per worker (``GraspEnv(num_envs=N)``), 4000 frames per batch as in
  the training config (x8 is the training default).

Prints frames/s and each set-up's ratio to the raw loop. Then one PPO
iteration split into collection and update time.

    python benchmarks/collection.py [--frames 4000] [--mount arm]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import ParallelEnv
from torchrl.weight_update import SharedMemWeightSyncScheme

from agents.config import load_config
from agents.networks import build_networks
from agents.torchrl_env import make_grasp_env
from graspsuite import suite


def raw_rate(task_kwargs, frames):
  env = suite.load("grasp", "train", seed=0, task_kwargs=task_kwargs)
  spec = env.action_spec()
  rng = np.random.default_rng(0)
  env.reset()
  start = time.perf_counter()
  for _ in range(frames):
    if env.step(rng.uniform(spec.minimum, spec.maximum)).last():
      env.reset()
  return frames / (time.perf_counter() - start)


def collector_rate(collector, frames):
  """frames/s over the batches after the first (start-up excluded)."""
  iterator = iter(collector)
  next(iterator)
  start = time.perf_counter()
  seen = 0
  for batch in iterator:
    seen += batch.numel()
    if seen >= frames:
      break
  rate = seen / (time.perf_counter() - start)
  collector.shutdown()
  return rate


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--frames", type=int, default=4000)
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  args = parser.parse_args()
  torch.set_num_threads(1)
  kwargs = {"task": "train", "task_kwargs": {"mount": args.mount}}
  probe = make_grasp_env(seed=0, **kwargs)
  actor, _, _ = build_networks(probe.observation_spec["observation"].shape[-1], probe.action_spec)
  batch = 1000
  total = args.frames + 2 * batch
  rates = {"raw": raw_rate(kwargs["task_kwargs"], args.frames)}
  rates["single"] = collector_rate(Collector(make_grasp_env, actor, frames_per_batch=batch,
                                             total_frames=total,
                                             create_env_kwargs=dict(kwargs, seed=0)), args.frames)
  parallel = ParallelEnv(2, make_grasp_env, create_env_kwargs=[dict(kwargs, seed=i) for i in range(2)])
  rates["parallel(2)"] = collector_rate(Collector(parallel, actor, frames_per_batch=batch,
                                                  total_frames=total), args.frames)
  rates["multisync(2)"] = collector_rate(MultiSyncCollector(
      [make_grasp_env] * 2, actor, num_workers=2, frames_per_batch=batch, total_frames=total,
      create_env_kwargs=[dict(kwargs, seed=i) for i in range(2)], cat_results="stack",
      weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)}), args.frames)
  for per_worker in (4, 8, 16):
    rates[f"multisync(2)x{per_worker}"] = collector_rate(MultiSyncCollector(
        [make_grasp_env] * 2, actor, num_workers=2, frames_per_batch=4 * batch,
        total_frames=5 * 4 * batch,
        create_env_kwargs=[dict(kwargs, seed=per_worker * i, num_envs=per_worker)
                           for i in range(2)],
        cat_results="stack",
        weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)}), 3 * 4 * batch)
  print(f"grasp/train, mount={args.mount}, {args.frames} frames each, 2 cores")
  for name, rate in rates.items():
    print(f"{name:14s} {rate:8.0f} frames/s   ratio to raw {rate / rates['raw']:.2f}")
  # One PPO iteration of the default config, split into collection and update.
  from agents.ppo import train  # pylint: disable=import-outside-toplevel
  import tempfile  # pylint: disable=import-outside-toplevel
  import csv  # pylint: disable=import-outside-toplevel
  with tempfile.TemporaryDirectory() as out:
    config = load_config(overrides=[f"env.task_kwargs.mount={args.mount}",
                                    "collector.total_frames=8000", f"logging.output_dir={out}",
                                    "logging.tensorboard=false", "normalization.init_steps=500"])
    train(config, progress=False)
    with open(f"{out}/progress.csv", newline="") as handle:
      rows = list(csv.DictReader(handle))
  last = rows[-1]
  print(f"PPO iteration (4000 frames, 10 epochs x 8 minibatches): collection "
        f"{float(last['collect_seconds']):.2f} s, update {float(last['update_seconds']):.2f} s")


if __name__ == "__main__":
  main()
