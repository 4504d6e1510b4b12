"""A Franka Emika Panda built from its modified DH parameters, as an Entity.

Primitive capsule links with the identified link masses, joint limits and
torque limits of :mod:`graspsuite.entities.panda_constants`. Each joint is
driven by a PD servo: an integrated-velocity position actuator (stiffness;
its set-point ramps at the commanded joint rate every 2 ms physics step) and
a velocity actuator (damping and velocity feed-forward). The low-level
controller in :mod:`graspsuite.control` anchors the set-points and writes the
rates once per control step.
Gravity of the links is compensated (``gravcomp``), as Franka's own
controller does.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from graspsuite.entities import panda_constants as consts
from graspsuite.entities.mount import ServoMount, ServoMountObservables

_ARM_RGBA = (0.92, 0.92, 0.94, 1.0)
_JOINT_RGBA = (0.15, 0.15, 0.17, 1.0)


def dh_body_frame(a, d, alpha):
  """Position and quaternion of a modified-DH child frame in its parent."""
  pos = (a, -d * math.sin(alpha), d * math.cos(alpha))
  quat = (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)
  return pos, quat


class PandaArm(ServoMount):
  """Seven-joint Panda with a flange site for attaching the hand."""

  def _build(self, name: str = "panda"):
    root = mjcf.RootElement(model=name)
    root.compiler.angle = "radian"
    self._mjcf_root = root
    root.default.geom.rgba = _ARM_RGBA
    base = root.worldbody.add("body", name="link0")
    self._base = base
    start, end, radius = consts.BASE_CAPSULE
    self._geoms = [base.add("geom", name="link0_geom", type="capsule", fromto=start + end,
                            size=(radius,), mass=4.0, rgba=_JOINT_RGBA)]
    self._links = []
    self._init_servos()
    parent = base
    for i, ((a, d, alpha), limits) in enumerate(zip(consts.DH, consts.JOINT_LIMITS)):
      pos, quat = dh_body_frame(a, d, alpha)
      link = parent.add("body", name=f"link{i + 1}", pos=pos, quat=quat, gravcomp=1.0)
      joint = link.add("joint", name=f"joint{i + 1}", type="hinge", axis=(0, 0, 1),
                       range=limits, limited=True, armature=consts.JOINT_ARMATURE[i],
                       damping=consts.JOINT_DAMPING[i],
                       actuatorfrclimited=True,
                       actuatorfrcrange=(-consts.JOINT_TORQUE_LIMITS[i],
                                         consts.JOINT_TORQUE_LIMITS[i]))
      start, end, radius = consts.LINK_CAPSULES[i]
      self._geoms.append(link.add("geom", name=f"link{i + 1}_geom", type="capsule",
                                  fromto=start + end, size=(radius,),
                                  mass=consts.LINK_MASSES[i]))
      # The joint torque limit applies to the sum of both servo actuators.
      self._add_servo(joint, f"joint{i + 1}", consts.JOINT_KP[i], consts.JOINT_KV[i],
                      consts.JOINT_SPEED_LIMITS[i], limits=limits, stop=True)
      self._links.append(link)
      parent = link
    # The base is welded to the world, so MuJoCo's parent-child filter does
    # not apply to it: exclude the base-shoulder pair explicitly.
    root.contact.add("exclude", name="base_shoulder", body1=base, body2=self._links[0])
    self._flange_site = parent.add("site", name="flange", pos=(0, 0, consts.FLANGE_D),
                                   size=(0.01,), group=4)
    centre, half = consts.BRACKET_BOX
    self._geoms.append(parent.add("geom", name="bracket", type="box", pos=centre, size=half,
                                  mass=consts.BRACKET_MASS, rgba=_JOINT_RGBA))
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.array(consts.BRACKET_ROTATION).reshape(-1))
    self._attachment_site = parent.add("site", name="hand_mount", pos=consts.BRACKET_OFFSET,
                                       quat=quat, size=(0.01,), group=4)

  def _build_observables(self):
    return PandaArmObservables(self)

  # Accessors.

  @property
  def root_body(self):
    return self._base

  @property
  def attachment_site(self):
    """End of the side-mount bracket; an attached hand's palm faces sideways."""
    return self._attachment_site

  @property
  def flange_site(self):
    return self._flange_site

  @property
  def links(self):
    return tuple(self._links)


class PandaArmObservables(ServoMountObservables):
  """Arm state; disabled unless a task enables it."""

  @composer.observable
  def joint_torques(self):
    return observable.MJCFFeature("qfrc_actuator", self._entity.joints)
