"""Where a control step's time goes.

    python benchmarks/profile_step.py [--task static] [--mount arm] [--steps 3000] [--cprofile]

Runs random-action steps and prints microseconds per control step spent in
each phase of ``GraspEnvironment.step`` (timed in place with
``time.perf_counter`` around the physics step, the task's hooks, the
observation updater and the reward), then what is left. ``--cprofile`` adds
the functions with the most own time under cProfile (which inflates Python
time about twofold; the phase split above does not).
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import pstats
import time

import numpy as np

from graspsuite import suite

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)


def _run(env, actions):
  """Steps a reset ``env`` through ``actions``, resetting at episode ends."""
  for action in actions:
    if env.step(action).last():
      env.reset()


def _time_phases(env, actions):
  """µs per control step by phase; patches the environment's parts in place."""
  spent = collections.Counter()

  def timed(owner, name, label):
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
      start = time.perf_counter()
      result = original(*args, **kwargs)
      spent[label] += time.perf_counter() - start
      return result
    setattr(owner, name, wrapper)

  env.reset()  # the first reset compiles the physics: patch what it built
  # pylint: disable=protected-access
  timed(env._physics, "step", "physics (mj_step, 10 substeps)")
  timed(env.task, "before_step", "task.before_step (IK, set-points, pushes)")
  timed(env.task, "after_step", "task.after_step (phases, stable grasp, safety)")
  timed(env._observation_updater, "update", "observables (5 policy observables)")
  timed(env._observation_updater, "get_observation", "observation dict")
  timed(env._observation_updater, "prepare_for_next_control_step", "observation schedule")
  timed(env.task, "get_reward", "task.get_reward (six terms)")
  timed(env, "reset", "episode resets")
  # pylint: enable=protected-access
  env.reset()
  start = time.perf_counter()
  _run(env, actions)
  total = time.perf_counter() - start
  steps = len(actions)
  rows = [(label, seconds / steps * 1e6) for label, seconds in spent.most_common()]
  rows.append(("the rest (composer's step, termination, TimeStep)",
               (total - sum(spent.values())) / steps * 1e6))
  return total / steps * 1e6, rows


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--task", default="static")
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--steps", type=int, default=3000)
  parser.add_argument("--cprofile", action="store_true")
  args = parser.parse_args()
  kwargs = {"mount": args.mount}
  spec = suite.load("grasp", args.task, seed=0, task_kwargs=kwargs).action_spec()
  actions = np.random.default_rng(0).uniform(spec.minimum, spec.maximum, size=(args.steps, 6))
  # Warm-up (compiled kernels, caches), then the timed run on a fresh environment.
  _time_phases(suite.load("grasp", args.task, seed=0, task_kwargs=kwargs), actions[:200])
  total, rows = _time_phases(suite.load("grasp", args.task, seed=0, task_kwargs=kwargs), actions)
  print(f"grasp/{args.task}, mount={args.mount}, {args.steps} random-action control steps: "
        f"{total:.0f} us/step ({1e6 / total:.0f} steps/s)")
  for label, micros in rows:
    print(f"  {micros:7.1f} us  {100 * micros / total:4.1f} %  {label}")
  if args.cprofile:
    env = suite.load("grasp", args.task, seed=0, task_kwargs=kwargs)
    env.reset()
    profiler = cProfile.Profile()
    profiler.runcall(_run, env, actions)
    pstats.Stats(profiler).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
