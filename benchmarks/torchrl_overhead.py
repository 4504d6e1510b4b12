"""What TorchRL's collector costs per frame, in one process.

For N environments stepped together (``GraspEnv(num_envs=N)``), one
``Collector`` over them with the real policy network against a plain loop
stepping the same N composer environments with random actions, in the same
process and the same run (round robin, each collector measurement against the
mean of plain loops just before and after it); the policy is the
``ProbabilisticActor`` itself ("actor") or the training collectors'
``SamplingPolicy`` around it ("sampler", the same draws). Also each policy
call alone on a batch of N, and the network inside it.

    python benchmarks/torchrl_overhead.py [--frames 4000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np
import torch
import tqdm
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.training.networks import build_networks
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import make_grasp_env
from collection import collector_rate, plain_rate  # the sibling benchmark's timing loops

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

TASK = {"task": "train", "task_kwargs": {"mount": "arm"}}


def collector_over(env, policy, frames):
  """frames/s of a Collector over ``env``, after its first batch."""
  batch = 1000
  return collector_rate(Collector(env, policy, frames_per_batch=batch, total_frames=frames + batch,
                                  auto_register_policy_transforms=False), frames)


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--frames", type=int, default=4000)
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  torch.set_num_threads(1)
  probe = make_grasp_env(seed=0, **TASK)
  actor, _, _ = build_networks(probe.observation_spec["observation"].shape[-1], probe.action_spec)
  policies = {"actor": actor, "sampler": SamplingPolicy(actor)}
  sizes = (1, 8, 16)
  envs = {n: make_grasp_env(seed=0, num_envs=n, **TASK) for n in sizes}
  ratios = {(n, name): [] for n in sizes for name in policies}
  for _ in tqdm.trange(args.repeats, desc="rounds"):
    for (n, name), measured in ratios.items():
      composer_envs = list(envs[n].worlds.environments)
      before = plain_rate(composer_envs, args.frames)
      rate = collector_over(envs[n], policies[name], args.frames)
      after = plain_rate(composer_envs, args.frames)
      measured.append(rate / (0.5 * (before + after)))
  print(f"grasp/train, mount=arm, one process, {args.repeats} rounds")
  print(f"{'envs':>4s} {'policy':>8s} {'collector / plain loop: median':>31s} {'(min-max)':>12s} "
        f"{'call us':>8s} {'network us':>11s}")
  network = actor.module[0].module
  for (n, name), measured in ratios.items():
    data = envs[n].reset()
    observation = data["observation"]
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
      call_us = min(timeit.repeat(lambda: policies[name](data.clone()), number=200,
                                  repeat=3)) / 200 * 1e6
      network_us = min(timeit.repeat(lambda: network(observation), number=200, repeat=3)) / 200 * 1e6
    print(f"{n:4d} {name:>8s} {np.median(measured):31.2f}   ({min(measured):.2f}-{max(measured):.2f}) "
          f"{call_us:8.0f} {network_us:11.0f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
