"""What the hand mounts share: servo-driven joints and a hand attachment site.

Each joint is driven by a PD servo made of two MuJoCo actuators: an
integrated-velocity actuator (stiffness kp; its set-point is the actuator's
activation, which ramps at the commanded rate every physics step) and a
velocity actuator (damping kv around the same commanded rate, i.e. velocity
feed-forward). :class:`~graspsuite.control.hand_motion.HandMotionController`
anchors the set-points and writes the rates once per control step.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable


class ServoMount(composer.Entity):
  """Base class. Subclasses build ``self._mjcf_root``, call :meth:`_add_servo`
  for every joint, and set ``self._attachment_site`` and ``self._geoms``; a
  joint added with ``stop=True`` ends an episode at its limit (:attr:`stop_joints`)."""

  def _init_servos(self):
    self._joints, self._position_actuators, self._velocity_actuators = [], [], []
    self._limits, self._speeds, self._stops = [], [], []

  def _add_servo(self, joint, name, kp, kv, speed, limits=None, force=None, stop=False):
    """PD servo on ``joint``; ``limits`` bound the set-point, ``force`` both
    actuators; ``stop``: reaching ``limits`` is a joint-limit failure."""
    force_kwargs = {} if force is None else dict(forcelimited=True, forcerange=(-force, force))
    servo = dict(kp=kp, ctrllimited=True, ctrlrange=(-speed, speed), **force_kwargs)
    if limits is not None:
      servo.update(actlimited=True, actrange=limits)
    actuators = self._mjcf_root.actuator
    self._position_actuators.append(actuators.add("intvelocity", name=f"{name}_position",
                                                  joint=joint, **servo))
    self._velocity_actuators.append(actuators.add(
        "velocity", name=f"{name}_velocity", joint=joint, kv=kv, ctrllimited=True,
        ctrlrange=(-speed, speed), **force_kwargs))
    self._joints.append(joint)
    self._limits.append(limits if limits is not None else (-np.inf, np.inf))
    self._speeds.append(speed)
    if stop:
      if limits is None:
        raise ValueError(f"joint {name!r} has no limits to stop at")
      self._stops.append(len(self._joints) - 1)

  def _build_observables(self):
    return ServoMountObservables(self)

  # Accessors.

  @property
  def mjcf_model(self):
    return self._mjcf_root

  @property
  def attachment_site(self):
    """Where the hand attaches; its +z is the hand's palm normal."""
    return self._attachment_site

  @property
  def joints(self):
    return tuple(self._joints)

  @property
  def geoms(self):
    """Collision geoms of the mount: contacts among them are self-collisions."""
    return tuple(self._geoms)

  @property
  def position_actuators(self):
    """Integrated-velocity servos, one per joint (the set-point is the activation)."""
    return tuple(self._position_actuators)

  @property
  def velocity_actuators(self):
    return tuple(self._velocity_actuators)

  @property
  def joint_limits(self):
    """(n, 2) joint ranges; infinite for unlimited joints."""
    return np.array(self._limits, dtype=float)

  @property
  def stop_joints(self):
    """Indices into :attr:`joints` of the joints whose limits end an episode
    when reached (the tasks' joint-limit failure): every joint of the arm, a
    floating mount's yaw where it has a stop."""
    return tuple(self._stops)

  @property
  def joint_speed_limits(self):
    return np.array(self._speeds, dtype=float)


class ServoMountObservables(composer.Observables):
  """Joint state of a mount; disabled unless a task enables it."""

  @composer.observable
  def joint_pos(self):
    return observable.MJCFFeature("qpos", self._entity.joints)

  @composer.observable
  def joint_vel(self):
    return observable.MJCFFeature("qvel", self._entity.joints)
