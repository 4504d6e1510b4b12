"""Shared fixtures: environments are costly to build, so build them once per module."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pathlib  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dm_control import composer  # noqa: E402

from graspsuite.numba_cache import source_digest  # noqa: E402
from graspsuite.tasks.grasp_world import GraspWorld  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED_YCB = ROOT.parent / "shared" / "ycb"
_KERNEL = re.compile(r"^@numba\.njit\(.*cache=True.*\)\ndef (\w+)", re.MULTILINE)


def _uncached_kernels():
  """The cached numba kernels of graspsuite/ and agents/ that have no cache
  entry for their current place in their file (module.function-line)."""
  missing = []
  for source in sorted([*ROOT.glob("graspsuite/**/*.py"), *ROOT.glob("agents/**/*.py")]):
    text = source.read_text()
    for match in _KERNEL.finditer(text):
      line = text.count("\n", 0, match.start()) + 1
      name = f"{source.stem}.{match.group(1)}-{line}"
      if not any((source.parent / "__pycache__").glob(f"{name}.py*.nbi")):
        missing.append(name)
  return missing


def _warm_marker():
  """A file that says the kernels were compiled for these exact sources: after
  an edit anywhere in the package every kernel recompiles (graspsuite/numba_cache.py)."""
  digest = source_digest(ROOT / "graspsuite")[:12] + source_digest(ROOT / "agents")[:12]
  return ROOT / ".pytest_cache" / f"kernels-warm-{digest}"


def pytest_configure(config):
  """Before any test process starts (in the xdist controller, or the one
  process), compiles the numba kernels once if their cache lacks any or the
  sources changed since (tests/kernel_warmup.py), one process per mount side by side."""
  marker = _warm_marker()
  if hasattr(config, "workerinput") or (marker.exists() and not _uncached_kernels()):
    return
  from tests.kernel_warmup import MOUNTS  # pylint: disable=import-outside-toplevel
  processes = [subprocess.Popen([sys.executable, "-m", "tests.kernel_warmup", mount], cwd=ROOT,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
               for mount in MOUNTS]
  failed = False
  for mount, process in zip(MOUNTS, processes):
    _, stderr = process.communicate()
    if process.returncode:  # the tests that need the kernels will say what is wrong
      failed = True
      warnings.warn(f"compiling the kernels on the {mount} mount failed: {stderr[-2000:]}")
  if not failed:
    for stale in marker.parent.glob("kernels-warm-*"):
      stale.unlink()
    marker.parent.mkdir(exist_ok=True)
    marker.touch()


def make_world(mount="floating", **kwargs):
  task = GraspWorld(mount=mount, **kwargs)
  env = composer.Environment(task, random_state=0, strip_singleton_obs_buffer_dim=True)
  env.reset()
  return env, task


@pytest.fixture(scope="module")
def floating_world():
  return make_world("floating")


@pytest.fixture(scope="module")
def arm_world():
  return make_world("arm")


def step(env, action, n=1):
  for _ in range(n):
    env.step(np.asarray(action, dtype=float))


def clear_workspace(task, physics):
  """Moves the prop out of the hand's way."""
  task.place_prop(physics, (0.0, 0.8), 0.0)
  physics.forward()
