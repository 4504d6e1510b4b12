"""PPO update cost: ClipPPOLoss on tensordicts against the analytic and compiled updates.

One real batch of the default config (grasp/train, 4000 frames collected by
the initial policy, advantages from GAE), then the same update (10 epochs x
8 minibatches of 500, Adam, gradient clipping) from the same weights, in
turn over rounds, each with fused Adam as training runs it: TorchRL's
ClipPPOLoss through a replay buffer (``ppo.loss=torchrl``, the reference),
the analytic update (:class:`agents.training.analytic_update.AnalyticUpdate`: the
same losses, the gradients in closed form in torch, no autograd) and the
compiled update (``ppo.loss=compiled``, the default: the analytic update's
epochs in one numba call; compiled before the rounds, or loaded from
numba's cache); prints seconds per update, microseconds per frame, and the
ratios to ClipPPOLoss's measured in each round, and the episode tracker's
cost on the batch (:class:`agents.training.episode_tracker.EpisodeTracker`).
Then the compiled update alone at each of ``--minibatch-sizes`` (the same
10 epochs: fewer, larger minibatch steps), with its cost relative to the
first size, in each round.

    python benchmarks/ppo_update.py [--rounds 3] [--minibatch-sizes 500 1000]
"""

from __future__ import annotations

import argparse
import copy
import time

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from agents.training.agent import make_agent
from agents.training.analytic_update import AnalyticUpdate
from agents.training.compiled_update import CompiledUpdate
from agents.training.config import load_config
from agents.training.episode_tracker import EpisodeTracker
from agents.training.loop import _torchrl_update
from agents.training.ppo_loss import LeanClipPPOLoss
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import make_grasp_env

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def _batch(config):
  kwargs = OmegaConf.to_container(config.env.task_kwargs)
  env = make_grasp_env(config.env.task, seed=0, task_kwargs=kwargs, num_envs=16,
                       backend="batched")
  actor, critic = make_agent(config)
  frames = int(config.collector.frames_per_batch)
  collector = Collector(env, SamplingPolicy(actor), frames_per_batch=frames, total_frames=frames)
  data = next(iter(collector))
  collector.shutdown()
  episodes = data.clone()  # [worlds, steps], as the tracker reads a batch
  ppo = config.ppo
  data["next", "reward"] = data["next", "reward"] * float(ppo.reward_scale)
  with torch.no_grad():
    GAE(gamma=float(ppo.gamma), lmbda=float(ppo.lmbda), value_network=critic,
        average_gae=False)(data)
  return actor, critic, data.reshape(-1), episodes


def _time_update(kind, actor, critic, data, config):
  actor, critic = copy.deepcopy(actor), copy.deepcopy(critic)
  ppo = config.ppo
  common = dict(clip_epsilon=float(ppo.clip_epsilon), entropy_coeff=float(ppo.entropy_coeff),
                critic_coeff=float(ppo.critic_coeff),
                normalize_advantage=bool(ppo.normalize_advantage))
  minibatch, epochs = int(ppo.minibatch_size), int(ppo.epochs)
  if kind in ("analytic", "compiled"):
    loss = LeanClipPPOLoss(actor, critic, **common)
  else:
    loss = ClipPPOLoss(actor, critic, entropy_bonus=common.pop("entropy_coeff") > 0,
                       loss_critic_type="l2", **common)
  optimizer = torch.optim.Adam(loss.parameters(), lr=float(ppo.lr), fused=True)
  start = time.perf_counter()
  if kind in ("analytic", "compiled"):
    update = AnalyticUpdate(loss) if kind == "analytic" else CompiledUpdate(loss)
    update.run(optimizer, data, epochs, minibatch, float(ppo.max_grad_norm))
  else:
    buffer = ReplayBuffer(storage=LazyTensorStorage(data.numel()),
                          sampler=SamplerWithoutReplacement(), batch_size=minibatch)
    _torchrl_update(loss, optimizer, buffer, data, epochs, data.numel() // minibatch,
                    float(ppo.max_grad_norm))
  return time.perf_counter() - start


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--rounds", type=int, default=3)
  parser.add_argument("--minibatch-sizes", type=int, nargs="+", default=[500, 1000])
  args = parser.parse_args()
  if any(size < 1 for size in args.minibatch_sizes):
    parser.error("--minibatch-sizes must be positive")
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = load_config()
  actor, critic, data, episodes = _batch(config)
  frames = data.numel()
  print(f"PPO update of one {frames}-frame batch ({config.ppo.epochs} epochs x "
        f"{frames // int(config.ppo.minibatch_size)} minibatches of {config.ppo.minibatch_size}), "
        "one torch thread")
  kinds = ("torchrl", "analytic", "compiled")
  _time_update("compiled", actor, critic, data, config)  # numba: compile or load its cache
  print("round  " + "".join(f"{kind + ' s':>16s}  us/frame" for kind in kinds)
        + "".join(f"  torchrl / {kind}" for kind in kinds[1:]))
  for k in range(args.rounds):
    seconds = [_time_update(kind, actor, critic, data, config) for kind in kinds]
    print(f"{k + 1:5d}  " + "".join(f"{t:16.3f}  {t / frames * 1e6:8.1f}" for t in seconds)
          + "".join(f"  {seconds[0] / t:{10 + len(kind)}.2f}"
                    for kind, t in zip(kinds[1:], seconds[1:])))
  tracker = EpisodeTracker()
  seconds = []
  for _ in range(20):
    start = time.perf_counter()
    tracker.update(episodes)
    seconds.append(time.perf_counter() - start)
  print(f"the episode tracker on the batch: {1e3 * np.median(seconds):.3f} ms (median of 20)")
  sizes = args.minibatch_sizes
  print(f"compiled update by minibatch size ({config.ppo.epochs} epochs); seconds, and / the first size")
  print("round  " + "  ".join(f"{size:>6d} s  ratio" for size in sizes))
  for k in range(args.rounds):
    seconds = []
    for size in sizes:
      sized = config.copy()
      sized.ppo.minibatch_size = size
      seconds.append(_time_update("compiled", actor, critic, data, sized))
    print(f"{k + 1:5d}  " + "  ".join(f"{t:8.3f}  {t / seconds[0]:5.2f}" for t in seconds))


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
