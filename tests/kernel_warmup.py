"""Compiles the suite's numba kernels into their on-disk cache before the tests start.

The kernels compile on first call (``numba.njit(cache=True)``) and a fresh
clone has no cache, so without this every test process, and every collector
worker they start, compiles the same kernels at once on a cold machine. The
controller runs ``python -m tests.kernel_warmup floating`` and ``... arm``
side by side (tests/conftest.py); each trains two iterations of 200 frames
on its mount (the batched worlds in a lean worker, the compiled draw and the
compiled update), steps a composer world with the scripted baseline and
batched worlds on two threads, and times a stable grasp. The controller
skips them where every kernel has its cache entry.
"""

import os
import sys
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")

MOUNTS = ("floating", "arm")


def warm(mount):
  """Runs the code paths that call every kernel, on ``mount``."""
  # pylint: disable=import-outside-toplevel
  from agents.evaluation.scripted import ScriptedGrasper
  from agents.train import main as train_main
  import numpy as np
  from graspsuite import suite
  from graspsuite.batched import BatchedGraspEnvironment
  from graspsuite.tasks.episode_state import stable_grasp_start
  with tempfile.TemporaryDirectory() as out:
    train_main(["--no-progress", "collector.kind=lean", "collector.workers=1",
                "collector.envs_per_worker=2", "collector.frames_per_batch=200",
                "collector.total_frames=400", "ppo.minibatch_size=100", "ppo.epochs=1",
                "logging.tensorboard=false", f"env.task_kwargs.mount={mount}",
                f"logging.output_dir={out}"])
  env = suite.load("grasp", "static", seed=0,
                   task_kwargs={"mount": mount, "privileged_observables": True})
  baseline = ScriptedGrasper()
  step = env.reset()
  for _ in range(50):
    step = env.step(baseline(step.observation))
  # Two physics threads (evaluation and the single collector use every core).
  worlds = BatchedGraspEnvironment("static", num_worlds=2, seed=0, physics_threads=2,
                                   task_kwargs={"mount": mount})
  worlds.reset()
  worlds.step(np.zeros((2, 6)))
  stable_grasp_start([[True, 3], [False, 1], [True, 2]], 1, 0.02)


if __name__ == "__main__":
  if len(sys.argv) != 2 or sys.argv[1] not in MOUNTS:
    sys.exit(f"usage: python -m tests.kernel_warmup {{{','.join(MOUNTS)}}}")
  warm(sys.argv[1])
