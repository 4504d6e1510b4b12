"""Training throughput against the physics limit, measured in one run.

1. States: the default config's training task under the shipped policy,
   acting stochastically as in training (16 worlds of the batched backend,
   ``--record-steps`` control steps each); every physics call's input is
   recorded, the step's commands set (``graspsuite.batched.recording``; the
   hand closed on the object in most).
2. The limit: those states replayed on one core with raw MuJoCo (set the
   state, ten 2 ms ``mj_step``s, the same model: the run's own physics, bit
   for bit), times the number
   of cores: ``limit = cores x raw control steps/s``. Measured before and
   after the set-ups below; their mean is the reference.
3. Collection: frames/s of the training collector (no update), the same
   policy, with each backend through TorchRL's MultiSyncCollector, with the
   batched backend through the lean collector (``collector.kind=lean``) with
   each of its draws (compiled, the default, and the actor's torch draw), and
   with the batched backend in one process (as many worlds, its physics on
   every core), in turn over rounds.
4. Training: ``agents.train`` with the default config, starting from the
   shipped weights (``init_from``) so that it visits the states of step 1,
   for ``--iterations`` iterations; frames/s over the iterations after the
   first (startup excluded), collection and update included, for five
   set-ups: the lean collector with the compiled update (the default), the
   same with the actor's torch draw (``collector.draw=torch``), the lean
   collector with TorchRL's ClipPPOLoss (``ppo.loss=torchrl``), TorchRL's
   MultiSyncCollector with the batched backend and ClipPPOLoss (the same run
   as the one before it, seed for seed), and the composer backend with
   ClipPPOLoss (the set-up of the first trained policies). The default
   config's is marked.

    python benchmarks/training_backend.py [--weights shipped|initial] [--rounds 2] [--iterations 12]
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing
import os
import pathlib
import tempfile
import time

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.collectors import make_collector
from agents.training.config import load_config
from agents.training.loop import train
from agents.training.sampling_policy import SamplingPolicy
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.batched.recording import PhysicsCallRecorder, recorded_calls, replay

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def record_states(config, actor, steps, worlds=16):
  """[(model, states)], one pair a world and episode: the inputs of every
  physics call (``graspsuite.batched.recording``: the step's commands set) of a
  stochastic rollout of ``actor`` on ``worlds`` worlds of the config's task,
  with its ``env.props`` cycled over them as training cycles them."""
  kwargs = OmegaConf.to_container(config.env.task_kwargs)
  props = config.env.get("props")
  world_props = [str(props[i % len(props)]) for i in range(worlds)] if props else None
  env = BatchedGraspEnvironment(config.env.task, worlds, seed=123, task_kwargs=kwargs,
                                props=world_props)
  recorder = PhysicsCallRecorder(env)
  observation = env.reset()
  policy = SamplingPolicy(actor)
  with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
    for _ in range(steps):
      td = TensorDict({"observation": torch.as_tensor(observation, dtype=torch.float32)},
                      batch_size=[worlds])
      out = env.step(policy(td)["action"].numpy().astype(np.float64), before_physics=recorder)
      observation = env.reset(out.last) if out.last.any() else out.observation
  return recorder.recording()


def raw_rate(recording, substeps=10, repeats=3):
  """Control steps/s of raw MuJoCo replaying a :func:`record_states`
  recording on one core, each state on its world's model: the fastest of
  ``repeats`` replays (a replay of the same states varies by about 10 % on a
  shared machine; the fastest is the machine's own rate)."""
  return recorded_calls(recording) / min(replay(recording, substeps) for _ in range(repeats))


def _replay_on(core, recording, substeps, barrier, results):
  os.sched_setaffinity(0, {core})
  barrier.wait()
  results.put(replay(recording, substeps))


def replay_on_cores(recording, cores, substeps=10):
  """Seconds of each of ``len(cores)`` processes (forked) replaying
  ``recording`` at once, each pinned to its core of ``cores``."""
  context = multiprocessing.get_context("fork")
  barrier, results = context.Barrier(len(cores)), context.Queue()
  processes = [context.Process(target=_replay_on, args=(core, recording, substeps, barrier, results))
               for core in cores]
  for process in processes:
    process.start()
  seconds = [results.get() for _ in processes]
  for process in processes:
    process.join()
  return seconds


def raw_rate_at_once(recording, substeps=10, repeats=3):
  """Control steps/s of every core replaying a :func:`record_states`
  recording at the same time (one process each): the limit the cores reach
  together, which two busy cores of a virtual machine need not reach at
  twice one core's (docs/performance.md); the fastest of ``repeats``."""
  cores = sorted(os.sched_getaffinity(0))
  calls = recorded_calls(recording) * len(cores)
  return calls / min(max(replay_on_cores(recording, cores, substeps)) for _ in range(repeats))


def collection_rate(config, actor, batches):
  """Frames/s of the config's collector over ``batches`` batches after the first."""
  frames = int(config.collector.frames_per_batch)
  collector = make_collector(config, actor, frames * (batches + 1), seed=0)
  count, start = 0, None
  for i, data in enumerate(collector):
    if i == 0:
      start = time.perf_counter()  # workers started, first batch in
      continue
    count += data.numel()
  rate = count / (time.perf_counter() - start)
  collector.shutdown()
  return rate


def training_rate(iterations, overrides=(), from_shipped=True):
  """Frames/s of agents.train over its iterations after the first."""
  with tempfile.TemporaryDirectory() as folder:
    config = load_config(overrides=[
        f"collector.total_frames={4000 * iterations}", f"logging.output_dir={folder}",
        "logging.tensorboard=false", f"logging.checkpoint_every={iterations}",
        *([f"init_from={SHIPPED_CHECKPOINT}"] if from_shipped else []), *overrides])
    train(config, progress=False)
    with open(pathlib.Path(folder) / "progress.csv", newline="") as handle:
      rows = list(csv.DictReader(handle))[1:]
  frames = sum(4000 for _ in rows)
  collect = sum(float(r["collect_seconds"]) for r in rows)
  update = sum(float(r["update_seconds"]) for r in rows)
  return frames / (collect + update), collect / len(rows), update / len(rows)


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--rounds", type=int, default=2)
  parser.add_argument("--batches", type=int, default=4, help="timed batches per collection")
  parser.add_argument("--iterations", type=int, default=12)
  parser.add_argument("--record-steps", type=int, default=300)
  parser.add_argument("--weights", choices=("shipped", "initial"), default="shipped",
                      help="policy of the recorded states and collections: the shipped "
                           "checkpoint (grasping states; training starts from it) or a fresh "
                           "network (the calm states of a run's first minutes; training "
                           "starts from scratch)")
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)  # the recorded rollout's sampling noise
  cores = os.cpu_count()
  config = load_config()
  actor, _ = make_agent(config, SHIPPED_CHECKPOINT if args.weights == "shipped" else None)
  recording = record_states(config, actor, args.record_steps)
  raws = [raw_rate(recording)]
  print(f"{config.env.task} ({config.env.task_kwargs.mount}), {args.weights} weights, "
        f"{recorded_calls(recording)} recorded states, "
        f"{cores} cores; default config: {config.collector.kind}, "
        f"{config.collector.workers} workers x {config.collector.envs_per_worker} worlds, "
        f"{config.collector.frames_per_batch} frames a batch")
  workers = int(config.collector.workers) * int(config.collector.envs_per_worker)
  variants = {
      "composer backend": ["env.backend=composer", "collector.kind=multisync"],
      "batched backend": ["env.backend=batched", "collector.kind=multisync"],
      "batched, lean collector": ["env.backend=batched", "collector.kind=lean",
                                  "collector.draw=compiled"],
      "batched, lean, torch draw": ["env.backend=batched", "collector.kind=lean",
                                    "collector.draw=torch"],
      f"batched, 1 process x {workers}": ["env.backend=batched", "collector.kind=single",
                                          f"collector.envs_per_worker={workers}"],
  }
  rates = {}
  for _ in range(args.rounds):
    for name, overrides in variants.items():
      rates.setdefault(name, []).append(
          collection_rate(load_config(overrides=overrides), actor, args.batches))
    raws.append(raw_rate(recording))
  shipped = args.weights == "shipped"
  compiled = "collector.draw=compiled"
  setups = {
      "training, lean collector + compiled update": [
          "collector.kind=lean", "env.backend=batched", "ppo.loss=compiled", compiled],
      "training, lean collector, torch draw + compiled update": [
          "collector.kind=lean", "env.backend=batched", "ppo.loss=compiled",
          "collector.draw=torch"],
      "training, lean collector + ClipPPOLoss": [
          "collector.kind=lean", "env.backend=batched", "ppo.loss=torchrl", compiled],
      "training, batched + ClipPPOLoss": ["collector.kind=multisync", "env.backend=batched",
                                          "ppo.loss=torchrl"],
      "training, composer + ClipPPOLoss": ["collector.kind=multisync", "env.backend=composer",
                                           "ppo.loss=torchrl"]}
  default = {f"collector.kind={config.collector.kind}", f"env.backend={config.env.backend}",
             f"ppo.loss={config.ppo.loss}", f"collector.draw={config.collector.draw}"}
  trainings = {}
  for name, overrides in setups.items():
    named = set(overrides)
    if not any(o.startswith("collector.draw=") for o in named):  # multisync: draw unused
      named.add(f"collector.draw={config.collector.draw}")
    if named == default:
      name += " (default config)"
    trainings[name] = training_rate(args.iterations, overrides, shipped)
  raws.append(raw_rate(recording))
  limit = cores * float(np.mean(raws))
  print(f"raw MuJoCo, one core: {' '.join(f'{r:.0f}' for r in raws)} control steps/s; "
        f"limit {limit:.0f} frames/s")
  print("set-up                                           frames/s   / limit")
  for name, values in rates.items():
    for k, value in enumerate(values):
      print(f"collection, {name:26s} round {k + 1}  {value:8.0f}   {value / limit:6.2f}")
  for name, (fps, collect, update) in trainings.items():
    print(f"{name:66s}  {fps:8.0f}   {fps / limit:6.2f}   (per iteration: collection "
          f"{collect:.2f} s, update {update:.2f} s; {args.iterations - 1} iterations)")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
