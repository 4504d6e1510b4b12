"""A hand-written reach / open / approach / close controller on privileged state.

It proves the world is graspable and serves as a baseline. It reads the true
palm position, hand yaw and object position from the observation (the task's
privileged observables) and returns the paper's action
``(v_x, v_y, yaw rate, tau_F1, tau_F2, tau_F3)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

_PALM_KEY = "privileged/palm_position"
_YAW_KEY = "privileged/hand_yaw"
_OBJECT_KEY = "privileged/object_position"
_FORCES_KEY = "privileged/inner_contact_forces"


@dataclasses.dataclass
class ScriptedGraspConfig:
  """Gains and thresholds of the scripted grasp."""
  position_gain: float = 4.0  # 1/s: commanded speed per metre of error
  yaw_gain: float = 3.0  # 1/s
  max_speed: float = 1.0  # m/s, the paper's bound
  standoff: float = 0.006  # m between the palm and the object face at the grasp
  pre_grasp_distance: float = 0.08  # m in front of the grasp point, to align first
  close_radius: float = 0.008  # m: close when the palm is this near its grasp point
  close_yaw_tolerance: float = 0.05  # rad
  palm_touch_force: float = 0.5  # N on the palm pad: the object is in the hand, close
  torque: float = 2.0  # N m


class ScriptedGrasper:
  """Phases: align behind the object, approach along the palm normal, close.

  Args:
    object_half_depth: half the object's extent along the approach, m.
  """

  # The privileged observables it reads, without their "privileged/" prefix
  # (batched trials hand it these alone).
  privileged_keys = tuple(key.split("/", 1)[1] for key in (_PALM_KEY, _YAW_KEY, _OBJECT_KEY,
                                                           _FORCES_KEY))

  def __init__(self, object_half_depth=0.035, config: ScriptedGraspConfig | None = None):
    self._half_depth = float(object_half_depth)
    self.config = config or ScriptedGraspConfig()
    self.reset()

  def reset(self):
    self.phase = "approach"
    self._yaw_target = None

  def __call__(self, observation):
    cfg = self.config
    palm = np.asarray(observation[_PALM_KEY]).reshape(3)
    yaw = float(np.asarray(observation[_YAW_KEY]).reshape(-1)[0])
    target = np.asarray(observation[_OBJECT_KEY]).reshape(3)
    offset = target[:2] - palm[:2]
    if self._yaw_target is None or self.phase == "approach":
      self._yaw_target = float(np.arctan2(offset[1], offset[0]))
    heading = np.array([np.cos(self._yaw_target), np.sin(self._yaw_target)])
    grasp_point = target[:2] - heading * (self._half_depth + cfg.standoff)
    yaw_error = float(np.angle(np.exp(1j * (self._yaw_target - yaw))))
    if self.phase == "approach":
      # Pre-grasp point first, then slide in along the palm normal.
      along = float((grasp_point - palm[:2]) @ heading)
      lateral = (grasp_point - palm[:2]) - along * heading
      aim = grasp_point if np.linalg.norm(lateral) < 0.02 else grasp_point - heading * cfg.pre_grasp_distance
      error = aim - palm[:2]
      arrived = np.linalg.norm(grasp_point - palm[:2]) < cfg.close_radius
      # A turned cube meets the palm with an edge before the face distance.
      touching = float(np.asarray(observation[_FORCES_KEY]).reshape(-1)[0]) > cfg.palm_touch_force
      if (arrived or touching) and abs(yaw_error) < cfg.close_yaw_tolerance:
        self.phase = "close"
      torque = -cfg.torque
    else:
      error = grasp_point - palm[:2]
      torque = cfg.torque
    velocity = cfg.position_gain * error
    speed = np.linalg.norm(velocity)
    if speed > cfg.max_speed:
      velocity *= cfg.max_speed / speed
    if self.phase == "close":
      velocity = np.zeros(2)
    yaw_rate = float(np.clip(cfg.yaw_gain * yaw_error, -1.0, 1.0))
    return np.array([velocity[0], velocity[1], yaw_rate, torque, torque, torque])
