"""How long the lean collector takes to its first batch, by worker start method.

In one process, ``--collectors`` lean collectors of 2 workers x 2 static
worlds (floating mount, ``draw=torch``) are built one after another, each
run to its first batch of 30 steps and shut down: first with spawned workers,
then with workers forked from the fork server the suite uses
(``agents/training/worker_processes.py``), then from a fork server that
imports the modules without stepping a world first, each method in a fresh interpreter of its
own so that neither finds the other's imports or server. Printed: the CPU
model, each collector's seconds to its first batch, and the fork server's
times over spawn's for every collector after the first.

    python benchmarks/worker_startup.py [--collectors 3]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import subprocess
import sys
import time

import benchmark_machine  # noqa: E402  (this folder's; the script's own directory is on sys.path)

# spawned workers; forked from the suite's fork server (its imports, then a
# world of each mount stepped once: agents/training/worker_warmup.py); forked
# from a server that only imports.
METHODS = ("spawn", "forkserver", "forkserver-cold")


def cpu_model():
  try:
    for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
      if line.startswith("model name"):
        return line.split(":", 1)[1].strip()
  except OSError:
    pass
  return platform.processor() or "unknown CPU"


def measure(method, collectors):
  """Seconds to the first batch of each collector, built in this process."""
  import torch  # pylint: disable=import-outside-toplevel
  from torch import multiprocessing  # pylint: disable=import-outside-toplevel
  from agents.training import lean_collector  # pylint: disable=import-outside-toplevel
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  from agents.training.agent import make_agent  # pylint: disable=import-outside-toplevel
  from agents.training.sampling_policy import SamplingPolicy  # pylint: disable=import-outside-toplevel
  if method == "spawn":
    lean_collector.worker_context = lambda: multiprocessing.get_context("spawn")
  if method == "forkserver-cold":  # the server imports the modules but steps no world
    from agents.training import worker_processes  # pylint: disable=import-outside-toplevel
    worker_processes.WORKER_MODULES = tuple(m for m in worker_processes.WORKER_MODULES
                                            if not m.endswith("worker_warmup"))
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  kwargs = [dict(task="static", task_kwargs={"mount": "floating"}, num_envs=2, backend="batched",
                 physics_threads=1, seed=11 + 2 * i, torch_seed=11 + i) for i in range(2)]
  seconds = []
  for _ in range(collectors):
    start = time.perf_counter()
    collector = lean_collector.LeanCollector(kwargs, SamplingPolicy(actor), 120, 120, draw="torch")
    next(iter(collector))
    collector.shutdown()
    seconds.append(time.perf_counter() - start)
  return seconds


def main():
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--collectors", type=int, default=3)
  parser.add_argument("--method", choices=METHODS, help=argparse.SUPPRESS)
  args = parser.parse_args()
  if args.method:  # one method, in this fresh interpreter
    print(json.dumps(measure(args.method, args.collectors)))
    return
  print(f"CPU: {cpu_model()}")
  results = {}
  for method in METHODS:
    out = subprocess.run([sys.executable, __file__, "--method", method,
                          "--collectors", str(args.collectors)],
                         capture_output=True, text=True, check=True)
    results[method] = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"{method:>10}: " + "  ".join(f"{s:5.1f} s" for s in results[method]))
  for method in METHODS[1:]:
    ratios = [f / s for f, s in zip(results[method][1:], results["spawn"][1:])]
    print(f"{method} / spawn, collectors 2..: " + "  ".join(f"{r:.2f}" for r in ratios))


if __name__ == "__main__":
  print(benchmark_machine.header(), flush=True)
  main()
