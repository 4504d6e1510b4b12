"""How long the lean collector and an evaluation pool take to start, by worker start method.

Collectors: in one process, ``--collectors`` lean collectors of 2 workers x 2
static worlds (floating mount, ``draw=torch``) are built one after another,
each run to its first batch of 30 steps and shut down: with spawned workers,
with workers forked from the fork server the suite uses
(``agents/training/worker_processes.py``), and from a fork server that only
imports the modules, without stepping a world first.

Evaluation pools: in one process, ``--evaluations`` evaluations of two static
trials (two workers, the lift test, the shipped policy) one after another,
as a training run's selections start theirs: with spawned workers, and
forked from the fork server (the default).

Each method runs in a fresh interpreter of its own, so that none finds
another's imports or server. Printed: each collector's seconds to its first
batch and each evaluation's seconds, and every method's times over spawn's
after the first.

    python benchmarks/worker_startup.py [--collectors 3] [--evaluations 3]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

# What each measure is timed with: spawned workers; forked from the suite's
# fork server (its imports, then a world of each mount stepped once:
# agents/training/worker_warmup.py); forked from a server that only imports.
METHODS = {"collectors": ("spawn", "forkserver", "forkserver-cold"),
           "evaluations": ("spawn", "forkserver")}


def _start_method(method):
  """Makes the suite's workers start by ``method`` in this process."""
  from torch import multiprocessing  # pylint: disable=import-outside-toplevel
  from agents.training import lean_collector, worker_processes  # pylint: disable=import-outside-toplevel
  if method == "spawn":
    context = multiprocessing.get_context("spawn")
    lean_collector.worker_context = worker_processes.worker_context = lambda: context
  if method == "forkserver-cold":  # the server imports the modules but steps no world
    worker_processes.WORKER_MODULES = tuple(m for m in worker_processes.WORKER_MODULES
                                            if not m.endswith("worker_warmup"))


def collectors(count):
  """Seconds to the first batch of each collector, built in this process."""
  import torch  # pylint: disable=import-outside-toplevel
  from agents.training import lean_collector  # pylint: disable=import-outside-toplevel
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  from agents.training.agent import make_agent  # pylint: disable=import-outside-toplevel
  from agents.training.sampling_policy import SamplingPolicy  # pylint: disable=import-outside-toplevel
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  kwargs = [dict(task="static", task_kwargs={"mount": "floating"}, num_envs=2, backend="batched",
                 physics_threads=1, seed=11 + 2 * i, torch_seed=11 + i) for i in range(2)]
  seconds = []
  for _ in range(count):
    start = time.perf_counter()
    collector = lean_collector.LeanCollector(kwargs, SamplingPolicy(actor), 120, 120, draw="torch")
    next(iter(collector))
    collector.shutdown()
    seconds.append(time.perf_counter() - start)
  return seconds


def evaluations(count):
  """Seconds of each two-trial evaluation, run in this process."""
  from agents.evaluation import protocol  # pylint: disable=import-outside-toplevel
  seconds = []
  with tempfile.TemporaryDirectory() as output:
    for _ in range(count):
      start = time.perf_counter()
      protocol.evaluate(trials=2, seed=0, workers=2, rows=("static",),
                        task_kwargs={"test": "lift"}, output=output, plot=False, progress=False)
      seconds.append(time.perf_counter() - start)
  return seconds


MEASURES = {"collectors": collectors, "evaluations": evaluations}


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--collectors", type=int, default=3)
  parser.add_argument("--evaluations", type=int, default=3)
  parser.add_argument("--measure", choices=list(MEASURES), help=argparse.SUPPRESS)
  parser.add_argument("--method", help=argparse.SUPPRESS)
  args = parser.parse_args()
  counts = {"collectors": args.collectors, "evaluations": args.evaluations}
  if args.method:  # one measure by one method, in this fresh interpreter
    _start_method(args.method)
    print(json.dumps(MEASURES[args.measure](counts[args.measure])))
    return
  for measure, methods in METHODS.items():
    results = {}
    for method in methods:
      out = subprocess.run([sys.executable, __file__, "--measure", measure, "--method", method,
                            f"--{measure}", str(counts[measure])],
                           capture_output=True, text=True, check=True)
      results[method] = json.loads(out.stdout.strip().splitlines()[-1])
      print(f"{measure}, {method:>15}: " + "  ".join(f"{s:5.1f} s" for s in results[method]))
    for method in methods[1:]:
      ratios = [f / s for f, s in zip(results[method][1:], results["spawn"][1:])]
      print(f"{measure}, {method} / spawn, after the first: "
            + "  ".join(f"{r:.2f}" for r in ratios))


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
