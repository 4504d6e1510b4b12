"""Gymnasium environments of every grasping task, for Gymnasium-based libraries.

    import gymnasium
    import graspsuite.gym  # registers the ids

    env = gymnasium.make("graspsuite/Grasp-dynamic_regrasp-v0", render_mode="rgb_array")
    env = gymnasium.make("graspsuite/Grasp-static-floating-v0", prop="can", test="lift")

One id per task and mount: ``graspsuite/Grasp-{task}-v0`` (arm mount) and
``graspsuite/Grasp-{task}-floating-v0``. Keyword arguments of
``gymnasium.make`` other than ``render_mode``, ``dict_observation`` and the
render size go to the task (:func:`graspsuite.suite.load`'s task kwargs).

* action: ``Box`` in the paper's units, (v_x, v_y [m/s], yaw rate [rad/s],
  tau_F1, tau_F2, tau_F3 [N m]), bounds +-1, +-1, +-1, +-2.
* observation: the paper's state as one flat ``Box`` of 17 float32 numbers in
  :data:`~graspsuite.tasks.grasp.POLICY_OBSERVATION_LAYOUT` order: object
  position in the hand frame (3, m), hand yaw (1, rad), proximal finger angles (3, rad), fingertip distances to
  the nearest observed key point (3, m), inner contact forces (7, N: palm,
  then proximal and distal pad of F1, F2, F3); ``dict_observation=True``
  gives the same numbers as a ``Dict`` by name.
* ``terminated``: the task's failure (discount 0: object out of the
  workspace, dropped in a test, arm limit, self collision, unstable physics);
  ``truncated``: the end of the task's time (400 steps, or the test phases).
* ``info``: ``reward_terms`` (the six unweighted terms) every step, and
  ``episode_metrics`` (lift and shake results, recovery time, why it ended).
* ``reset(seed=...)`` seeds everything random in the task (placement,
  pushes, sensor noise); ``render_mode="rgb_array"`` renders offscreen
  (``MUJOCO_GL=egl`` without a display).
"""

from __future__ import annotations

import collections

import gymnasium
import numpy as np
from gymnasium import spaces

from graspsuite import suite
from graspsuite.tasks.grasp import POLICY_OBSERVATION_LAYOUT
from graspsuite.tasks.grasp_world import ACTION_MAXIMUM, ACTION_MINIMUM

MOUNTS = ("arm", "floating")
CAMERAS = ("front", "side", "top")


def env_id(task, mount="arm"):
  """The registered id of ``task`` on ``mount``."""
  return f"graspsuite/Grasp-{task}-v0" if mount == "arm" else f"graspsuite/Grasp-{task}-{mount}-v0"


class GraspGymEnv(gymnasium.Env):
  """A Gymnasium view of ``graspsuite.suite.load("grasp", task)``."""

  metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

  def __init__(self, task="static", mount="arm", render_mode=None, dict_observation=False,
               width=320, height=240, camera="side", **task_kwargs):
    if render_mode not in (None, "rgb_array"):
      raise ValueError(f"unknown render_mode {render_mode!r}; valid: rgb_array (or None)")
    if camera not in CAMERAS:
      raise ValueError(f"unknown camera {camera!r}; valid: {', '.join(CAMERAS)}")
    self.render_mode = render_mode
    self._dict_observation = bool(dict_observation)
    self._size = (int(height), int(width))
    self._camera = camera
    self._env = suite.load("grasp", task, task_kwargs=dict(task_kwargs, mount=mount))
    self._keys = self._env.task.policy_observation_keys
    if tuple(k for k, _ in POLICY_OBSERVATION_LAYOUT) != tuple(self._keys):
      raise RuntimeError(f"observation layout {POLICY_OBSERVATION_LAYOUT} does not match "
                         f"{self._keys}")
    self.action_space = spaces.Box(ACTION_MINIMUM.astype(np.float32),
                                   ACTION_MAXIMUM.astype(np.float32), dtype=np.float32)
    if self._dict_observation:
      self.observation_space = spaces.Dict(collections.OrderedDict(
          (key, spaces.Box(-np.inf, np.inf, (size,), np.float32))
          for key, size in POLICY_OBSERVATION_LAYOUT))
    else:
      size = sum(n for _, n in POLICY_OBSERVATION_LAYOUT)
      self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)

  @property
  def composer_env(self):
    """The underlying dm_control composer environment."""
    return self._env

  def _observation(self, timestep):
    parts = collections.OrderedDict(
        (key, np.asarray(timestep.observation[key], dtype=np.float32).reshape(-1))
        for key in self._keys)
    return parts if self._dict_observation else np.concatenate(list(parts.values()))

  def _info(self):
    task = self._env.task
    return {"reward_terms": dict(task.reward_terms), "episode_metrics": task.episode_metrics}

  def reset(self, *, seed=None, options=None):
    super().reset(seed=seed)
    if seed is not None:
      self._env.random_state.seed(seed)
    timestep = self._env.reset()
    return self._observation(timestep), self._info()

  def step(self, action):
    action = np.asarray(action, dtype=np.float64)
    timestep = self._env.step(action)
    last = timestep.last()
    terminated = bool(last and timestep.discount == 0.0)
    truncated = bool(last and not terminated)
    return (self._observation(timestep), float(timestep.reward), terminated, truncated,
            self._info())

  def render(self):
    if self.render_mode != "rgb_array":
      return None
    height, width = self._size
    return self._env.physics.render(height=height, width=width, camera_id=self._camera)

  def close(self):
    if self._env is not None:
      self._env.close()
      self._env = None


def _register():
  for _, task in suite.ALL_TASKS:
    for mount in MOUNTS:
      name = env_id(task, mount)
      if name not in gymnasium.registry:
        gymnasium.register(name, entry_point="graspsuite.gym:GraspGymEnv",
                           kwargs={"task": task, "mount": mount})


_register()
ENV_IDS = tuple(env_id(task, mount) for _, task in suite.ALL_TASKS for mount in MOUNTS)
