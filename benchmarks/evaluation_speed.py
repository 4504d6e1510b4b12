"""Seconds of evaluation trials four ways, in one process, in one run.

1. TorchRL's actor call each step (the distribution built, its
   log-probability computed) on one composer environment a trial: how
   evaluation ran before ``DeterministicAction``;
2. ``DeterministicAction`` on one composer environment a trial
   (``--backend composer``);
3. the batched backend with the action's normaliser and MLP called as
   modules (``nn.Sequential``), as ``DeterministicAction`` did until
   2026-12-24;
4. ``DeterministicAction`` on the batched backend (the default): the row's
   trials on worlds stepped together, the layers called as functions.

Each way runs the same trials (``--trials`` of each ``--rows`` row from seed
1000, the lift test, the shipped policy, one core) and must give the same
lifts; the ratios are the point (the machine is shared).

    python benchmarks/evaluation_speed.py [--trials 16] [--rows static shallow_regrasp]
"""

from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from tensordict import TensorDict  # noqa: E402
from torchrl.envs.utils import ExplorationType, set_exploration_type  # noqa: E402

from agents.evaluation import protocol  # noqa: E402
from agents.evaluation.batched_trials import BatchedTrials, worlds_for  # noqa: E402
from agents.evaluation.policies import make_policy  # noqa: E402
from agents.training.networks import DeterministicAction  # noqa: E402
from graspsuite.tasks.grasp import flat_policy_observation  # noqa: E402

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


class ActorCallPolicy:
  """The trained policy acting through TorchRL's actor call, as before."""

  def __init__(self, policy):
    self._actor = policy.actor

  def reset(self):
    pass

  def __call__(self, observation):
    flat = flat_policy_observation(observation).astype(np.float32)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
      td = self._actor(TensorDict({"observation": torch.from_numpy(flat)}, batch_size=()))
    return td["action"].numpy().astype(np.float64)


class ModuleCallAction(DeterministicAction):
  """``DeterministicAction`` with its normaliser and MLP called as modules
  (one ``nn.Sequential`` call, the same kernels through ``nn.Module.__call__``),
  as it acted until 2026-12-24."""

  def __init__(self, actor):
    super().__init__(actor)
    net = actor.module[0].module  # Sequential(normaliser, MLP, scale)
    self._normalize, self._layers = torch.nn.Sequential(net[0], net[1]), ()


def module_call_policy(policy):
  """``policy`` (a TrainedPolicy) acting through :class:`ModuleCallAction`."""
  acting = copy.copy(policy)
  acting._act = ModuleCallAction(policy.actor)  # pylint: disable=protected-access
  return acting


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--trials", type=int, default=16)
  parser.add_argument("--rows", nargs="+", default=["static", "shallow_regrasp"])
  args = parser.parse_args()
  torch.set_num_threads(1)
  kwargs = {"mount": "arm", "test": "lift"}
  policy = make_policy("trained")
  seeds = list(range(1000, 1000 + args.trials))
  print(f"shipped policy, rows {', '.join(args.rows)}, {args.trials} trials each, lift test, "
        f"one process")

  def composer(acting):
    protocol._WORKER.update(policy=acting, task_kwargs=kwargs, envs={})
    for row in args.rows:  # environments built outside the timing
      protocol._env_for(row, None)
    start = time.perf_counter()
    records = [protocol.run_trial(row, seed) for row in args.rows for seed in seeds]
    return time.perf_counter() - start, records

  def batched(acting):
    trials = {row: BatchedTrials(acting, row, worlds_for(len(seeds)), None, kwargs)
              for row in args.rows}
    for row in args.rows:  # the first reset's one-time compiles outside the timing
      trials[row].run(seeds[:1])
    start = time.perf_counter()
    records = [r for row in args.rows for r in trials[row].run(seeds)]
    return time.perf_counter() - start, records

  results = {"TorchRL actor call, composer": composer(ActorCallPolicy(policy)),
             "DeterministicAction, composer": composer(policy),
             "module calls, batched": batched(module_call_policy(policy)),
             "DeterministicAction, batched": batched(policy)}
  base = results["TorchRL actor call, composer"][0]
  steps = sum(r["steps"] for r in results["DeterministicAction, batched"][1])
  reference = results["TorchRL actor call, composer"][1]
  print("way                                seconds   us a step   x faster   same records")
  for name, (seconds, records) in results.items():
    print(f"{name:34s} {seconds:8.1f} {seconds / steps * 1e6:10.0f} {base / seconds:9.2f}   "
          f"{records == reference}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
