"""Collection throughput on this machine, with the real policy network.

Measured in one run, on grasp/train (arm mount unless --mount floating):

* raw: one environment stepped in a plain Python loop with random actions
  (the composer environment, no TorchRL);
* raw x2 processes: two raw loops side by side (the two-core ceiling);
* single: TorchRL ``Collector`` over one environment;
* parallel: TorchRL's default scale-out, one ``Collector`` over ``ParallelEnv(2)``;
  (these two act with the ``ProbabilisticActor`` itself, as TorchRL does);
* multisync: ``MultiSyncCollector`` with two worker processes, one env each,
  acting through ``agents.training.sampling_policy.SamplingPolicy`` as training does;
* multisync x4 / x8 / x16 / x32: the same with 4 to 32 environments stepped
  together per worker (``GraspEnv(num_envs=N)``), 4000 frames per batch as in
  the training config (x8 is the training default).

The machine is shared and its speed drifts within a run, so every set-up is
measured ``--repeats`` times in round-robin order, each measurement against
the mean of raw loops run just before and just after it; printed are the
median frames/s and the median (min-max) ratio to the raw loop. Then one
PPO iteration of the default config, split into collection and update time.

    python benchmarks/collection.py [--frames 4000] [--mount arm] [--repeats 3]
"""

from __future__ import annotations

import argparse
import multiprocessing
import time

import numpy as np
import torch
import tqdm
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import ParallelEnv
from torchrl.weight_update import SharedMemWeightSyncScheme

from agents.training.config import load_config
from agents.training.networks import build_networks
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import make_grasp_env
from graspsuite import suite

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def plain_rate(envs, frames, seed=0):
  """frames/s of composer environments stepped in turn with random actions."""
  rng = np.random.default_rng(seed)
  spec = envs[0].action_spec()
  for env in envs:
    env.reset()
  start, seen = time.perf_counter(), 0
  while seen < frames:
    for env in envs:
      if env.step(rng.uniform(spec.minimum, spec.maximum)).last():
        env.reset()
      seen += 1
  return seen / (time.perf_counter() - start)


def raw_rate(task_kwargs, frames):
  """frames/s of one grasp/train environment in a plain loop."""
  return plain_rate([suite.load("grasp", "train", seed=0, task_kwargs=task_kwargs)], frames)


def _raw_rate_worker(task_kwargs, frames, queue):
  queue.put(raw_rate(task_kwargs, frames))


def side_by_side_raw_rate(task_kwargs, frames):
  """Aggregate frames/s of two raw loops in two processes: this machine's
  ceiling for any two-process set-up."""
  context = multiprocessing.get_context("spawn")
  queue = context.Queue()
  workers = [context.Process(target=_raw_rate_worker, args=(task_kwargs, frames, queue))
             for _ in range(2)]
  for worker in workers:
    worker.start()
  rates = [queue.get() for _ in workers]
  for worker in workers:
    worker.join()
  return sum(rates)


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
  parser.add_argument("--repeats", type=int, default=3, help="rounds over all set-ups")
  args = parser.parse_args()
  torch.set_num_threads(1)
  kwargs = {"task": "train", "task_kwargs": {"mount": args.mount}}
  probe = make_grasp_env(seed=0, **kwargs)
  actor, _, _ = build_networks(probe.observation_spec["observation"].shape[-1], probe.action_spec)
  policy = SamplingPolicy(actor)  # what training collects with (TorchRL's set-ups: the actor)
  batch = 1000
  total = args.frames + 2 * batch

  def sync():
    """A fresh weight-sync scheme (one per collector)."""
    return {"policy": SharedMemWeightSyncScheme(atomic=True)}

  def multisync(per_worker):
    """Two workers, ``per_worker`` environments each, the training batch size."""
    return MultiSyncCollector(
        [make_grasp_env] * 2, policy, num_workers=2, frames_per_batch=4 * batch,
        total_frames=5 * 4 * batch,
        create_env_kwargs=[dict(kwargs, seed=per_worker * i, num_envs=per_worker)
                           for i in range(2)],
        cat_results="stack", weight_sync_schemes=sync())

  setups = {
      "single": (lambda: Collector(make_grasp_env, actor, frames_per_batch=batch,
                                   total_frames=total, create_env_kwargs=dict(kwargs, seed=0)),
                 args.frames),
      "parallel(2)": (lambda: Collector(
          ParallelEnv(2, make_grasp_env, create_env_kwargs=[dict(kwargs, seed=i) for i in range(2)]),
          actor, frames_per_batch=batch, total_frames=total), args.frames),
      "multisync(2)": (lambda: MultiSyncCollector(
          [make_grasp_env] * 2, policy, num_workers=2, frames_per_batch=batch, total_frames=total,
          create_env_kwargs=[dict(kwargs, seed=i) for i in range(2)], cat_results="stack",
          weight_sync_schemes=sync()), args.frames),
  }
  for per_worker in (4, 8, 16, 32):
    setups[f"multisync(2)x{per_worker}"] = (lambda n=per_worker: multisync(n), 3 * 4 * batch)
  rows = [("raw x2 processes", lambda: side_by_side_raw_rate(kwargs["task_kwargs"], args.frames))]
  rows += [(name, lambda make=make, frames=frames: collector_rate(make(), frames))
           for name, (make, frames) in setups.items()]
  ratios = {name: [] for name, _ in rows}
  rates = {name: [] for name, _ in rows}
  for _ in tqdm.trange(args.repeats, desc="rounds"):
    for name, measure in rows:  # round robin: drift hits every set-up alike
      before = raw_rate(kwargs["task_kwargs"], args.frames)
      rate = measure()
      raw = 0.5 * (before + raw_rate(kwargs["task_kwargs"], args.frames))
      rates[name].append(rate)
      ratios[name].append(rate / raw)
  print(f"grasp/train, mount={args.mount}, 2 cores, {args.repeats} rounds; each measurement's "
        "raw rate is the mean of raw loops just before and just after it")
  print(f"{'set-up':18s} {'frames/s':>9s} {'ratio to raw: median':>21s} {'(min-max)':>12s}")
  for name, _ in rows:
    print(f"{name:18s} {np.median(rates[name]):9.0f} {np.median(ratios[name]):21.2f} "
          f"  ({min(ratios[name]):.2f}-{max(ratios[name]):.2f})")
  # One PPO iteration of the default config, split into collection and update.
  from agents.training.loop import train  # pylint: disable=import-outside-toplevel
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
  print(benchmark_machine.header(), flush=True)
  main()
