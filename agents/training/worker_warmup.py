"""What a collector worker compiles before its first step, done once in the fork server.

A worker's first reset and step load every compiled kernel it runs from
numba's on-disk cache (the physics call, the hands' motion, the state
reader, the episode bookkeeping) and compile numba's typed-list methods for
the readers' per-world lists, which no cache keeps: seconds of one core in
every worker, at every collector start (a recipe run starts about 25). The
fork server imports this module before it forks any worker
(:data:`agents.training.worker_processes.WORKER_MODULES`); the import steps
a small batched world of each mount once, so that every forked worker
starts with those functions loaded. It seeds nothing a worker keeps: each
worker builds its own worlds and seeds its own generators
(``tests/test_lean_collector.py`` holds the batches bit for bit). The
physics runs on the calling thread (``physics_threads=1``): the server
starts no thread pool that its forks would inherit.
"""

from __future__ import annotations

import numpy as np

from graspsuite.batched import BatchedGraspEnvironment
from graspsuite.tasks.grasp_world import ACTION_MINIMUM

MOUNTS = ("arm", "floating")


def warm_up():
  """Resets and steps a two-world batched ``train`` environment of each mount."""
  for mount in MOUNTS:
    env = BatchedGraspEnvironment("train", 2, seed=0, physics_threads=1,
                                  task_kwargs={"mount": mount})
    env.reset()
    env.step(np.zeros((2, len(ACTION_MINIMUM))))


try:
  warm_up()
except Exception:  # pylint: disable=broad-except
  # Only a head start: a world that cannot be built here fails in the worker
  # itself, with its own error, instead of taking the fork server down.
  pass
