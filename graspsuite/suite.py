"""Registry and loader of the grasping tasks.

    env = graspsuite.suite.load("grasp", "dynamic_regrasp", seed=0)

Task kwargs (all optional): ``prop`` (cube, cylinder, can, mustard_bottle,
wood_block), ``ycb_root`` (folder of real YCB meshes), ``test`` (none, lift,
shake_12, shake_15, lift_and_shake), ``mount`` (arm, floating), ``noise_std``
(key-point noise, m), ``partial_view`` (bool), ``reward_weights`` (mapping of
term to weight), ``beta`` (train only), ``close_finger_share`` (train only:
the share of the other starts in the close-finger state), ``contact_count`` (regions,
points), ``lift_probability`` and ``train_hold_steps`` (train only),
``test_hand_motion`` (robot, policy), ``push_time`` (start, training: when
the dynamic rows' push acts), ``stable_speed_frame`` (hand, world: against
what the stable-grasp test of the recovery time measures the object's
speed), ``stable_break_steps`` (control steps in a row that test may fail
without ending a stable grasp), ``breakaway`` (bool),
``privileged_observables`` (bool), ``randomization`` (factors of the world
drawn every episode: ``{"object_mass": [0.5, 2.0], ...}``,
:mod:`graspsuite.tasks.randomization`), ``floating_yaw_range`` (the floating
hand's yaw stop, ``(-2.5, 2.5)`` as the Panda wrist; default none).
"""

from __future__ import annotations

import inspect

from dm_control import composer

from graspsuite.environment import GraspEnvironment
from graspsuite.tasks.grasp import GraspTask
from graspsuite.tasks.grasp_world import GraspWorld
from graspsuite.tasks.perception import PerceptionSettings
from graspsuite.tasks.scenarios import SCENARIOS

DOMAINS = {"grasp": tuple(SCENARIOS)}
ALL_TASKS = tuple((domain, task) for domain, tasks in DOMAINS.items() for task in tasks)

TASK_KWARGS = ("prop", "ycb_root", "test", "mount", "noise_std", "partial_view", "reward_weights",
               "beta", "close_finger_share", "contact_count", "lift_probability",
               "train_hold_steps", "test_hand_motion", "push_time", "train_push_at_start",
               "stable_speed_frame", "stable_break_steps", "breakaway", "privileged_observables",
               "randomization", "floating_yaw_range", "object_workspace")
# The MJCF never changes between episodes: compile it once.
# An unstable physics state ends the episode (terminated_by="physics") instead
# of raising: a long training run goes on past one bad step.
_ENVIRONMENT_DEFAULTS = {"strip_singleton_obs_buffer_dim": True, "max_reset_attempts": 10,
                         "recompile_mjcf_every_episode": False,
                         "raise_exception_on_physics_error": False}


def task_kwarg_defaults():
  """{name: default} of the task kwargs whose default is a plain value (a
  string, number, bool or None) in :class:`GraspTask`'s or
  :class:`GraspWorld`'s signature: a task kwarg set to it changes nothing."""
  defaults = {}
  for init in (GraspWorld.__init__, GraspTask.__init__):
    for parameter in inspect.signature(init).parameters.values():
      plain = parameter.default is None or isinstance(parameter.default, (str, int, float, bool))
      if parameter.name in TASK_KWARGS and parameter.default is not parameter.empty and plain:
        defaults[parameter.name] = parameter.default
  return defaults


def build_task(task_name, **task_kwargs):
  """The :class:`GraspTask` of a registered scenario."""
  unknown = sorted(set(task_kwargs) - set(TASK_KWARGS))
  if unknown:
    raise ValueError(f"unknown task kwargs {unknown}; valid: {', '.join(TASK_KWARGS)}")
  perception_kwargs = {}
  if "noise_std" in task_kwargs:
    perception_kwargs["noise_std"] = float(task_kwargs.pop("noise_std"))
  if "partial_view" in task_kwargs:
    perception_kwargs["partial_view"] = bool(task_kwargs.pop("partial_view"))
  return GraspTask(scenario=task_name, perception=PerceptionSettings(**perception_kwargs),
                   **task_kwargs)


def load(domain, task, seed=None, task_kwargs=None, environment_kwargs=None):
  """A :class:`~graspsuite.environment.GraspEnvironment` (a ``composer.Environment``
  that steps a control step's physics substeps in one MuJoCo call) for ``(domain, task)``.

  Args:
    domain: "grasp".
    task: one of ``DOMAINS[domain]``.
    seed: seed of the environment's random state (placements, pushes, noise).
    task_kwargs: see the module docstring.
    environment_kwargs: passed to ``composer.Environment``, plus
      ``single_call_substeps`` (default True; False runs composer's own
      per-substep loop, same trajectories, slower) (defaults:
      ``strip_singleton_obs_buffer_dim=True``, ``max_reset_attempts=10``,
      ``recompile_mjcf_every_episode=False``,
      ``raise_exception_on_physics_error=False``).
  """
  if domain not in DOMAINS:
    raise ValueError(f"unknown domain {domain!r}; valid domains: {', '.join(DOMAINS)}")
  if task not in DOMAINS[domain]:
    raise ValueError(f"unknown task {task!r} in domain {domain!r}; valid tasks: "
                     f"{', '.join(DOMAINS[domain])}")
  environment_kwargs = dict(environment_kwargs or {})
  valid_env = (set(inspect.signature(composer.Environment.__init__).parameters)
               | {"single_call_substeps"}) - {"self", "task"}
  unknown = sorted(set(environment_kwargs) - valid_env)
  if unknown:
    raise ValueError(f"unknown environment kwargs {unknown}; valid: {', '.join(sorted(valid_env))}")
  task_object = build_task(task, **dict(task_kwargs or {}))
  kwargs = dict(_ENVIRONMENT_DEFAULTS)
  kwargs.update(environment_kwargs)
  return GraspEnvironment(task_object, random_state=seed, **kwargs)
