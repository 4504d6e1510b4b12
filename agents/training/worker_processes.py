"""Where the lean collector's worker processes come from: a fork server that
imported their modules once.

A spawned worker is a fresh interpreter that imports torch, TensorDict,
TorchRL, dm_control and the suite again, about 5 s of one core before it
builds its worlds (a collector of two workers took 10-12 s to its first
batch of 30 steps on a 2-core AMD EPYC, benchmarks/worker_startup.py). The
fork server does those imports once per parent process, then steps a small
world of each mount (agents/training/worker_warmup.py, its last import), and
forks every later worker from that state, the compiled functions of a
worker's first step loaded: the next collector of the same process (a
curriculum stage, the tests' many small collectors) reaches its first batch
in under a second (0.7-0.8 s on a 2-core AMD EPYC,
benchmarks/worker_startup.py). The first collector waits for the server's
imports and warm-up, which run on one core where two spawned workers import
side by side. A forked worker shares nothing with the learner but what it
is sent, as a spawned one: the server was started before the parent did any
work, and the batches are bit for bit the spawned workers'
(tests/test_lean_collector.py compares them with TorchRL's collector).
Evaluation pools fork from the same server (agents/evaluation/protocol.py):
a training run's selections start theirs in about a second instead of
importing everything again each time.
"""

from __future__ import annotations

from torch import multiprocessing

# What every worker imports: the lean collector's worker loop and the worlds it
# builds; then the compiled functions of a worker's first step, loaded once
# (agents/training/worker_warmup.py).
WORKER_MODULES = ("agents.training.lean_collector", "agents.training.torchrl_env",
                  "agents.training.worker_warmup")


def worker_context():
  """The multiprocessing context the lean collector's workers start from."""
  context = multiprocessing.get_context("forkserver")
  context.set_forkserver_preload(list(WORKER_MODULES))
  return context
