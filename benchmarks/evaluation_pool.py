"""How long an evaluation pool takes, spawned against forked from the fork server.

In one process, ``--evaluations`` evaluations of two static trials (two
workers, the lift test, the shipped policy) run one after another, as a
training run's selections do: first with spawned workers (the earlier
default), then forked from the collectors' fork server
(``agents/training/worker_processes.py``, the default), each method in a
fresh interpreter of its own. Printed: each evaluation's seconds, and the
fork server's time over spawn's for every evaluation after the first.

    python benchmarks/evaluation_pool.py [--evaluations 3]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

METHODS = ("spawn", "forkserver")


def measure(method, evaluations):
  """Seconds of each evaluation, run in this process."""
  import multiprocessing  # pylint: disable=import-outside-toplevel
  import tempfile  # pylint: disable=import-outside-toplevel
  from agents.evaluation import protocol  # pylint: disable=import-outside-toplevel
  from agents.training import worker_processes  # pylint: disable=import-outside-toplevel
  if method == "spawn":
    context = multiprocessing.get_context("spawn")
    worker_processes.worker_context = lambda: context
  seconds = []
  with tempfile.TemporaryDirectory() as output:
    for _ in range(evaluations):
      start = time.perf_counter()
      protocol.evaluate(trials=2, seed=0, workers=2, rows=("static",),
                        task_kwargs={"test": "lift"}, output=output, plot=False, progress=False)
      seconds.append(time.perf_counter() - start)
  return seconds


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--evaluations", type=int, default=3)
  parser.add_argument("--method", choices=METHODS, help=argparse.SUPPRESS)
  args = parser.parse_args()
  if args.method:  # one method, in this fresh interpreter
    print(json.dumps(measure(args.method, args.evaluations)))
    return
  results = {}
  for method in METHODS:
    out = subprocess.run([sys.executable, __file__, "--method", method,
                          "--evaluations", str(args.evaluations)],
                         capture_output=True, text=True, check=True)
    results[method] = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"{method:>10}: " + "  ".join(f"{s:5.1f} s" for s in results[method]))
  ratios = [f / s for f, s in zip(results["forkserver"][1:], results["spawn"][1:])]
  print("fork server / spawn, evaluations 2..: " + "  ".join(f"{r:.2f}" for r in ratios))


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
