"""Raw MuJoCo on recorded states: each world's states in a row against the worlds in turn.

A collector worker steps its 16 worlds in turn, each with its own model and
data; the physics limit (``training_backend.raw_rate``) replays each world's
states in a row. This replays the same states both ways, three times each,
alternately, and prints the ratio of the fastest: what stepping the worlds
in turn costs the cache. The floating stage of the default config, the
policy of ``--checkpoint``, ``--record-steps`` steps a world.

    python benchmarks/replay_order.py [--checkpoint PATH] [--record-steps 150]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import torch

from agents.evaluation.policies import SHIPPED_CHECKPOINT
from agents.training.agent import make_agent
from agents.training.config import load_config
from agents.training.curriculum import stages
from graspsuite.batched.recording import STATE
from training_backend import record_states

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def _replay(pairs, order):
  start = time.perf_counter()
  for model, data, state in order(pairs):
    mujoco.mj_setState(model, data, state, STATE)
    mujoco.mj_step(model, data, 10)
  return time.perf_counter() - start


def in_a_row(pairs):
  return ((model, data, state) for model, data, states in pairs for state in states)


def steps_in_turn(pairs):
  """[[(model, data, state)]]: step k of every recorded episode, then step
  k + 1 (an episode that ended sooner drops out), one list a step."""
  return [[(model, data, states[k]) for model, data, states in pairs if k < len(states)]
          for k in range(max(len(states) for _, _, states in pairs))]


def in_turn(pairs):
  return (call for step in steps_in_turn(pairs) for call in step)


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--checkpoint", default=str(SHIPPED_CHECKPOINT))
  parser.add_argument("--record-steps", type=int, default=150)
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = {stage.name: stage for stage in stages(load_config())}["floating"].config
  actor, _ = make_agent(config, args.checkpoint)
  pairs = [(model, mujoco.MjData(model), states)
           for model, states in record_states(config, actor, args.record_steps)]
  row, turn = [], []
  for _ in range(3):
    row.append(_replay(pairs, in_a_row))
    turn.append(_replay(pairs, in_turn))
  print(f"each world in a row {' '.join(f'{t:.3f}' for t in row)} s, the worlds in turn "
        f"{' '.join(f'{t:.3f}' for t in turn)} s; in turn / in a row {min(turn) / min(row):.3f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
