"""Shared fixtures: environments are costly to build, so build them once per module."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pathlib  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dm_control import composer  # noqa: E402

from graspsuite.tasks.grasp_world import GraspWorld  # noqa: E402

SHARED_YCB = pathlib.Path(__file__).resolve().parents[2] / "shared" / "ycb"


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
