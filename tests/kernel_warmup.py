"""Compiles the suite's numba kernels into their on-disk cache before the tests start.

The kernels compile on first call (``numba.njit(cache=True)``) and a fresh
clone has no cache, so without this every test process, and every collector
worker they start, compiles the same kernels at once on a cold machine. The
controller runs ``python -m tests.kernel_warmup floating`` and ``... arm``
side by side (tests/conftest.py). The floating one trains two iterations of
200 frames in its own process (the batched worlds and the compiled update);
the arm one steps batched worlds on one thread and on two and draws actions
with the compiled draw; each steps a composer world with the scripted
baseline. The controller skips them where every kernel has its cache entry.
"""

import os
import sys
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")

MOUNTS = ("floating", "arm")


def warm(mount):
  """Runs the code paths that call every kernel of ``mount``, in this process."""
  # pylint: disable=import-outside-toplevel
  import numpy as np
  from agents.evaluation.scripted import ScriptedGrasper
  from agents.train import main as train_main
  from agents.training.agent import make_agent
  from agents.training.compiled_draw import CompiledDraw
  from agents.training.config import load_config
  from agents.training.sampling_policy import SamplingPolicy
  from graspsuite import suite
  from graspsuite.batched import BatchedGraspEnvironment
  from graspsuite.tasks.episode_state import stable_grasp_start
  if mount == "floating":  # the batched worlds on one thread and the compiled update
    with tempfile.TemporaryDirectory() as out:
      train_main(["--no-progress", "collector.kind=single", "collector.envs_per_worker=2",
                  "collector.frames_per_batch=200", "collector.total_frames=400",
                  "env.physics_threads=1", "ppo.minibatch_size=100", "ppo.epochs=1",
                  "logging.tensorboard=false", f"env.task_kwargs.mount={mount}",
                  f"logging.output_dir={out}"])
    stable_grasp_start([[True, 3], [False, 1], [True, 2]], 1, 0.02)
  else:  # on one thread and on two (evaluation's), and the lean workers' compiled draw
    for threads in (1, 2):
      worlds = BatchedGraspEnvironment("train", num_worlds=2, seed=0, physics_threads=threads,
                                       task_kwargs={"mount": mount})
      observation = worlds.reset()
      for _ in range(20):
        worlds.step(np.zeros((2, 6)))
    CompiledDraw(SamplingPolicy(make_agent(load_config())[0]))(observation)
  env = suite.load("grasp", "static", seed=0,
                   task_kwargs={"mount": mount, "privileged_observables": True})
  baseline = ScriptedGrasper()
  step = env.reset()
  for _ in range(50):
    step = env.step(baseline(step.observation))


if __name__ == "__main__":
  if len(sys.argv) != 2 or sys.argv[1] not in MOUNTS:
    sys.exit(f"usage: python -m tests.kernel_warmup {{{','.join(MOUNTS)}}}")
  warm(sys.argv[1])
