"""Where a collector worker's control step goes, with the batched backend.

One process as a training worker runs it: ``--worlds`` worlds of the
default config's task and objects (its first worker's), one physics
thread, the default network's policy (stochastic; fresh weights, the calm
states of a run's start, or ``--checkpoint``'s). Prints, per world and control
step, the time of each part measured in place (the policy's call and the
parts of ``BatchedGraspEnvironment.step``: the before-step half, the physics
call, the measurements, the after-step half with the read-outs, the policy
observation), once with each of the lean collector's draws
(``agents.training.lean_collector.DRAWS``: the compiled one and the actor's torch
operations), the policy's call again when nothing runs between calls, and
per step of all worlds a plain loop (policy + worlds) against TorchRL's
``Collector`` over the same environment (the torch draw, as TorchRL's
collectors use it) and against the lean collector's worker loop with each
draw.

    python benchmarks/worker_profile.py [--worlds 8] [--steps 600] [--mount arm|floating] [--checkpoint PATH] [key=value ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from omegaconf import OmegaConf
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.training.agent import make_agent
from agents.training.collectors import training_props, worker_props
from agents.training.config import load_config
from agents.training.lean_collector import DRAWS, _WorkerLoop, empty_batch, make_draw
from agents.training.sampling_policy import SamplingPolicy
from agents.training.torchrl_env import make_grasp_env
from graspsuite.batched.environment import STEP_PARTS
from graspsuite.tasks.grasp import POLICY_OBSERVATION_SIZE
from graspsuite.tasks.grasp_world import ACTION_MINIMUM

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

PARTS = ("policy",) + STEP_PARTS


def _policy(config, checkpoint=None):
  return SamplingPolicy(make_agent(config, checkpoint)[0])


def _act(draw, observation):
  """The actions of one draw, as the lean collector's workers draw them."""
  return draw(observation)[2].astype(np.float64)


def profile_parts(env, draw, steps):
  """Microseconds per world-step of the policy's call and of each part of
  ``BatchedGraspEnvironment.step`` (its own clock, ``part_seconds``)."""
  worlds = env.worlds
  n = worlds.num_worlds
  observation = worlds.reset()
  for _ in range(2):  # compiles the physics kernel and the step-state lists' methods
    observation = worlds.step(_act(draw, observation)).observation
  observation = worlds.reset()
  totals = dict.fromkeys(PARTS, 0.0)
  for _ in range(steps):
    acting = time.perf_counter()
    actions = _act(draw, observation)
    totals["policy"] += time.perf_counter() - acting
    out = worlds.step(actions, part_seconds=totals)
    observation = worlds.reset(out.last) if out.last.any() else out.observation
  return {part: seconds / steps / n * 1e6 for part, seconds in totals.items()}


def policy_alone(draw, observation, steps):
  """Microseconds per world-step of the policy called back to back, nothing
  between the calls (its caches stay warm)."""
  _act(draw, observation)
  start = time.perf_counter()
  for _ in range(steps):
    _act(draw, observation)
  return (time.perf_counter() - start) / steps / observation.shape[0] * 1e6


def plain_loop(env, draw, steps):
  """Microseconds per step of all worlds: policy and worlds, nothing else."""
  worlds = env.worlds
  observation = worlds.reset()
  start = time.perf_counter()
  for _ in range(steps):
    out = worlds.step(_act(draw, observation))
    observation = worlds.reset(out.last) if out.last.any() else out.observation
  return (time.perf_counter() - start) / steps * 1e6


def collector_loop(env, policy, steps):
  """Microseconds per step of all worlds through TorchRL's Collector."""
  frames = env.batch_size[0] * steps
  collector = Collector(env, policy, frames_per_batch=frames, total_frames=2 * frames)
  batches = iter(collector)
  next(batches)  # warm-up batch
  start = time.perf_counter()
  next(batches)
  elapsed = time.perf_counter() - start
  collector.shutdown()
  return elapsed / steps * 1e6


def lean_loop(env_kwargs, draw, steps, worlds):
  """Microseconds per step of all worlds through the lean collector's worker loop."""
  loop = _WorkerLoop(env_kwargs, draw, empty_batch(worlds, steps, POLICY_OBSERVATION_SIZE,
                                                     len(ACTION_MINIMUM)))
  loop.collect()  # warm-up batch
  start = time.perf_counter()
  loop.collect()
  return (time.perf_counter() - start) / steps * 1e6


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--worlds", type=int, default=8)
  parser.add_argument("--steps", type=int, default=600)
  parser.add_argument("--mount", choices=("arm", "floating"), default=None,
                      help="the mount (default: the default config's)")
  parser.add_argument("--checkpoint", default=None,
                      help="the policy's weights (default: fresh ones, the calm states of a "
                           "run's start)")
  parser.add_argument("overrides", nargs="*", help="config overrides (key=value), e.g. env.props=null")
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = load_config(overrides=args.overrides)
  if args.mount is not None:
    config.env.task_kwargs.mount = args.mount
  kwargs = OmegaConf.to_container(config.env.task_kwargs)
  policy = _policy(config, args.checkpoint)
  draws = {kind: make_draw(policy, kind) for kind in DRAWS}
  # The first worker's worlds, with the config's objects as training gives them.
  props = worker_props(training_props(config), 0, args.worlds)
  env_kwargs = dict(task=config.env.task, seed=0, task_kwargs=kwargs, num_envs=args.worlds,
                    backend="batched", physics_threads=1, props=props)
  env = make_grasp_env(**env_kwargs)
  parts, plain, alone, lean = {}, {}, {}, {}
  with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
    for _ in range(2):  # alternately, twice each
      for kind, draw in draws.items():
        parts.setdefault(kind, []).append(profile_parts(env, draw, args.steps))
        plain.setdefault(kind, []).append(plain_loop(env, draw, args.steps))
    for kind, draw in draws.items():
      alone[kind] = policy_alone(draw, env.worlds.reset(), args.steps)
  collected = [collector_loop(env, policy, args.steps) for _ in range(2)]
  for _ in range(2):
    for kind, draw in draws.items():
      lean.setdefault(kind, []).append(lean_loop(env_kwargs, draw, args.steps, args.worlds))
  weights = args.checkpoint or "fresh"
  print(f"{config.env.task} ({config.env.task_kwargs.mount}), {args.worlds} worlds "
        f"({' '.join(props) if props else kwargs.get('prop', 'cube')}), one physics thread, "
        f"stochastic policy ({weights} weights), {args.steps} control steps; default draw "
        f"{config.collector.get('draw', 'compiled')}")
  header = "".join(f"  {kind + ' draw, 2 runs':>24s}" for kind in DRAWS)
  print(f"part, us per world-step{header}")
  def cells(values):
    return "".join(f"  {' '.join(f'{v:8.1f}' for v in runs):>24s}" for runs in values)
  for part in PARTS + ("sum",):
    values = [[sum(run.values()) if part == "sum" else run[part] for run in parts[kind]]
              for kind in DRAWS]
    print(f"{part:23s}{cells(values)}")
  for kind in DRAWS:
    in_place = np.mean([run["policy"] for run in parts[kind]])
    print(f"{kind} draw alone, called back to back: {alone[kind]:.1f} us per world-step "
          f"({in_place / alone[kind]:.1f}x less than in place)")
  print(f"step of all {args.worlds} worlds, us: TorchRL Collector (torch draw) "
        f"{' '.join(f'{v:.0f}' for v in collected)}")
  for kind in DRAWS:
    print(f"  {kind} draw: plain loop {' '.join(f'{v:.0f}' for v in plain[kind])}, "
          f"lean collector {' '.join(f'{v:.0f}' for v in lean[kind])}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
