"""Where the state reader's time goes in place: its compiled calls, their dispatch, its Python.

A collector worker's ``BatchStateReader`` (``graspsuite/tasks/batch_state.py``)
reads every world after the physics: ``measure`` (the contacts gathered
from each world's ``mjData``, one compiled call, each task handed its
results) and ``perceive`` (each task's noise draw, one compiled call, each
task handed its view). Here one worker's 16 worlds of the default config
(``--mount``, its objects) run the shipped policy (stochastic, the compiled
draw) for ``--steps`` control steps; after each step the reader is timed
part by part, in place (right after the physics) and again at once on the
same state (its memory then in the caches). Also timed, on the last state:
each compiled call's dispatch alone (the same arguments to a compiled
function that does nothing) and the call once more. Prints µs a world-step
(medians over the steps).

    python benchmarks/reader_parts.py [--mount arm|floating] [--steps 300] [--checkpoint PATH]
"""

from __future__ import annotations

import argparse
import inspect
import time

import numba
import numpy as np
import torch
from omegaconf import OmegaConf

from agents.training.agent import make_agent
from agents.training.collectors import training_props, worker_props
from agents.training.config import load_config
from agents.training.lean_collector import make_draw
from agents.training.sampling_policy import SamplingPolicy
from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.tasks import batch_state

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

WORLDS = 16
SHIPPED = "agents/checkpoints/ppo_grasp.pt"


def _does_nothing_like(kernel):
  """A compiled function with ``kernel``'s parameters that returns at once."""
  names = list(inspect.signature(kernel.py_func).parameters)
  namespace = {}
  exec(f"def nothing({', '.join(names)}):\n  return 0\n", namespace)  # pylint: disable=exec-used
  return numba.njit(namespace["nothing"])


def _capture(module, name, store):
  """Replaces ``module.name`` by a wrapper that times each call and keeps its
  last arguments in ``store``; returns the original."""
  kernel = getattr(module, name)

  def timed(*args):
    start = time.perf_counter()
    result = kernel(*args)
    store.setdefault(name + " seconds", []).append(time.perf_counter() - start)
    store[name] = args
    return result
  setattr(module, name, timed)
  return kernel


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--mount", choices=("arm", "floating"), default="arm")
  parser.add_argument("--steps", type=int, default=300)
  parser.add_argument("--checkpoint", default=SHIPPED)
  args = parser.parse_args()
  torch.set_num_threads(1)
  torch.manual_seed(0)
  config = load_config()
  config.env.task_kwargs.mount = args.mount
  draw = make_draw(SamplingPolicy(make_agent(config, args.checkpoint)[0]), "compiled")
  props = worker_props(training_props(config), 0, WORLDS)
  env = BatchedGraspEnvironment(config.env.task, WORLDS, seed=0, physics_threads=1, props=props,
                                task_kwargs=OmegaConf.to_container(config.env.task_kwargs))
  calls = {}
  kernels = {name: _capture(batch_state, name, calls)
             for name in ("_measure_worlds", "_perceive_worlds")}
  observation = env.reset()
  with torch.no_grad():
    for _ in range(3):  # compiles every call on the way
      observation = env.step(draw(observation)[2].astype(np.float64)).observation
    observation = env.reset()
    reader = env._reader  # pylint: disable=protected-access
    times = {key: [] for key in ("measure in place", "measure again", "perceive in place",
                                 "perceive again", "contact views", "hand-back to tasks",
                                 "noise draws")}
    for name in kernels:
      times[f"{name}: in place"], times[f"{name}: again"] = [], []
    contacts = 0
    for _ in range(args.steps):
      calls.clear()
      parts = {}
      out = env.step(draw(observation)[2].astype(np.float64), part_seconds=parts)
      times["measure in place"].append(parts["measurements"])
      times["perceive in place"].append(parts["policy observation"])
      contacts += sum(world.physics.data.ncon for world in env.environments)
      start = time.perf_counter()
      reader.measure()
      times["measure again"].append(time.perf_counter() - start)
      start = time.perf_counter()
      reader.perceive()
      times["perceive again"].append(time.perf_counter() - start)
      for name in kernels:  # the step's own call, then this one
        times[f"{name}: in place"].append(calls[name + " seconds"][0])
        times[f"{name}: again"].append(calls[name + " seconds"][1])
      start = time.perf_counter()
      np.concatenate([world.physics.data.contact.geom for world in env.environments])
      times["contact views"].append(time.perf_counter() - start)
      held = [task._perceived[1:] for task in env.tasks]  # pylint: disable=protected-access
      start = time.perf_counter()
      for task, world, view in zip(env.tasks, env.environments, held):
        task.store_perception(world.physics, *view)
      times["hand-back to tasks"].append(time.perf_counter() - start)
      start = time.perf_counter()
      for task in env.tasks:
        task.draw_perception_noise()
      times["noise draws"].append(time.perf_counter() - start)
      observation = env.reset(out.last) if out.last.any() else out.observation
    for name, kernel in kernels.items():
      setattr(batch_state, name, kernel)
      nothing = _does_nothing_like(kernel)
      nothing(*calls[name])
      for label, function in (("dispatch alone", nothing), ("the call, once more", kernel)):
        seconds = []
        for _ in range(args.steps):
          start = time.perf_counter()
          function(*calls[name])
          seconds.append(time.perf_counter() - start)
        times[f"{name}: {label}"] = seconds
      lists = sum(isinstance(a, numba.typed.List) for a in calls[name])
      print(f"{name}: {len(calls[name])} arguments, {lists} of them typed lists")
  print(f"{config.env.task} ({args.mount}), {WORLDS} worlds ({' '.join(props)}), the policy "
        f"{args.checkpoint}, {args.steps} control steps; {contacts / args.steps / WORLDS:.1f} "
        f"contacts a world")
  print("part (us a world-step, the median over steps)")
  for name, seconds in times.items():
    print(f"  {name:42s} {np.median(seconds) / WORLDS * 1e6:7.1f}")


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
