"""Which states the physics limit replays: each physics call's input against the state after each step.

The limit is raw MuJoCo doing a run's own physics. Recorded after each
control step, a state still holds the commands that step consumed; the
run's next physics call starts from it with the before-step half's new
commands and pushes. Here a trained policy (``--checkpoint``, stochastic as
in training) runs 16 worlds of each stage of the default config
(``--stages``, one worker's worlds and objects) for ``--steps`` control
steps, and both are recorded: each physics call's input
(``graspsuite.batched.recording``, replayed bit for bit as the call) and
the state after each step (what the limit replayed before). Printed, µs a
world-step on one core: the run's own physics call (its part clock), and
the fastest of ``--repeats`` replays of each recording, alternately.

    python benchmarks/limit_states.py [--checkpoint PATH] [--stages floating final] [--steps 400]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from omegaconf import OmegaConf

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.collectors import training_props, worker_props
from agents.training.config import load_config
from agents.training.curriculum import stages
from agents.training.lean_collector import make_draw
from agents.training.sampling_policy import SamplingPolicy
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.batched.recording import PhysicsCallRecorder, recorded_calls, replay

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

WORLDS = 16


def measure(config, checkpoint, steps, repeats):
  """(physics call, replay of the inputs, replay of the after-step states), µs a world-step."""
  torch.manual_seed(0)
  actor, _ = make_agent(config, checkpoint)
  draw = make_draw(SamplingPolicy(actor), "compiled")
  env = BatchedGraspEnvironment(config.env.task, WORLDS, seed=0,
                                task_kwargs=OmegaConf.to_container(config.env.task_kwargs),
                                physics_threads=1,
                                props=worker_props(training_props(config), 0, WORLDS))
  inputs, after_steps = PhysicsCallRecorder(env), PhysicsCallRecorder(env)
  parts = {}
  observation = env.reset()
  for _ in range(steps):
    out = env.step(draw(observation)[2].astype(np.float64), part_seconds=parts,
                   before_physics=inputs)
    after_steps()
    observation = env.reset(out.last) if out.last.any() else out.observation
  substeps = env.environments[0].n_sub_steps
  recordings = (inputs.recording(), after_steps.recording())
  best = [np.inf, np.inf]
  for _ in range(repeats):
    for k, recording in enumerate(recordings):
      best[k] = min(best[k], replay(recording, substeps) / recorded_calls(recording))
  return parts["physics"] / (steps * WORLDS) * 1e6, best[0] * 1e6, best[1] * 1e6


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--checkpoint", default=str(SHIPPED_CHECKPOINT))
  parser.add_argument("--stages", nargs="+", default=["floating", "final"])
  parser.add_argument("--steps", type=int, default=400)
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  torch.set_num_threads(1)
  recipe = {stage.name: stage for stage in stages(load_config())}
  unknown = [name for name in args.stages if name not in recipe]
  if unknown:
    parser.error(f"unknown stages {unknown}; the default config's: {', '.join(recipe)}")
  print(f"policy {args.checkpoint}, {WORLDS} worlds, {args.steps} control steps, one core; "
        "us a world-step")
  print("stage      physics call   replay: inputs   after-step states   after-step / inputs")
  for name in args.stages:
    call, inputs, after = measure(recipe[name].config, args.checkpoint, args.steps, args.repeats)
    print(f"{name:10s} {call:12.1f}   {inputs:14.1f}   {after:17.1f}   {after / inputs:19.2f}",
          flush=True)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
