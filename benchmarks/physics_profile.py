"""Where ``mj_step`` spends its time, stage by stage, in the states training visits.

Records the states a policy visits (stochastic, 16 worlds of the default
config's training task and objects, ``--mount``, ``--steps`` control
steps: ``training_backend.record_states``), then replays each with ten 2 ms
``mj_step`` calls on one core with MuJoCo's own stage timers on
(``mjcb_time``) and prints each stage's share of the step, with the mean
number of contacts, constraint rows and solver iterations. The timers add
a Python call per timed stage, so the shares, not the absolute times, are
the point; ``training_backend.raw_rate`` times the same states without
them.

    python benchmarks/physics_profile.py [--weights shipped|initial] [--mount arm|floating] [--steps 200]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import torch
from omegaconf import OmegaConf

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.config import load_config
from graspsuite.batched.recording import STATE
from training_backend import raw_rate, record_states

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

# The stages to print, in the order mj_step runs them (mjtTimer).
STAGES = ("POS_KINEMATICS", "POS_INERTIA", "POS_COLLISION", "POS_MAKE", "POS_PROJECT",
          "VELOCITY", "ACTUATION", "CONSTRAINT", "ADVANCE")


def profile(recording, substeps=10):
  """({stage: seconds}, step seconds, means of ncon, nefc, solver iterations)."""
  mujoco.set_mjcb_time(time.perf_counter)
  try:
    totals = dict.fromkeys(STAGES + ("STEP",), 0.0)
    ncon, nefc, iterations, count = 0, 0, 0, 0
    for model, states in recording:
      data = mujoco.MjData(model)
      for state in states:
        mujoco.mj_setState(model, data, state, STATE)
        for _ in range(substeps):
          mujoco.mj_step(model, data)
          ncon += data.ncon
          nefc += data.nefc
          iterations += int(data.solver_niter[0])
          count += 1
      for stage in totals:  # the timers add up over every step of this data
        totals[stage] += data.timer[getattr(mujoco.mjtTimer, f"mjTIMER_{stage}")].duration
  finally:
    mujoco.set_mjcb_time(None)
  step = totals.pop("STEP")
  return totals, step, ncon / count, nefc / count, iterations / count


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--weights", choices=("shipped", "initial"), default="shipped")
  parser.add_argument("--mount", choices=("arm", "floating"), default="arm")
  parser.add_argument("--steps", type=int, default=200)
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = load_config(overrides=[f"env.task_kwargs.mount={args.mount}"])
  actor, _ = make_agent(config, SHIPPED_CHECKPOINT if args.weights == "shipped" else None)
  recording = record_states(config, actor, args.steps)
  props = OmegaConf.to_container(config.env.props) if config.env.props else ["cube"]
  print(f"{config.env.task} ({args.mount}), {args.weights} weights, objects {props}, "
        f"{sum(len(s) for _, s in recording)} states; untimed: "
        f"{raw_rate(recording):.0f} control steps/s on one core")
  stages, step, ncon, nefc, iterations = profile(recording)
  print(f"per physics step: {ncon:.1f} contacts, {nefc:.1f} constraint rows, "
        f"{iterations:.2f} solver iterations")
  print("stage            share of mj_step")
  for stage, seconds in stages.items():
    print(f"{stage.lower():16s} {seconds / step:8.2f}")
  print(f"{'other':16s} {1 - sum(stages.values()) / step:8.2f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
