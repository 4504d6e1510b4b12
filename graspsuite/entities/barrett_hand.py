"""The Barrett Hand BH8-28x as a composer Entity, built from primitive geoms.

Three fingers: F1 and F2 on (fixed) spread axes, F3 fixed opposite them. Each
finger has a torque-driven proximal joint and a distal joint that an equality
constraint couples to 1/3 of the proximal angle. Every link is split into an
inner pad (palm side, carries a touch sensor, counts as an *inner* contact) and
an outer shell (back of the link, knuckle housing: an *outer* contact).

All numbers live in :mod:`graspsuite.entities.barrett_constants`.
"""

from __future__ import annotations

import math

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from graspsuite.entities import barrett_constants as consts
from graspsuite.per_model import PerModel

# Collision bits: hand geoms collide with everything of bit 1 (props, ground,
# arm) but not with each other (neighbouring links of a real hand touch at
# their housings; they are not contacts the tasks should count).
_HAND_CONTYPE = 2
_HAND_CONAFFINITY = 1

_SHELL_RGBA = (0.25, 0.25, 0.27, 1.0)
_PAD_RGBA = (0.75, 0.35, 0.30, 1.0)


def _quat_about(axis, angle):
  axis = np.asarray(axis, dtype=float)
  axis = axis / np.linalg.norm(axis)
  return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


class BarrettHand(composer.Entity):
  """A three-fingered Barrett Hand with inner/outer contact zones.

  Args:
    name: model name (prefix of every element).
    spread: angle of the F1/F2 spread axes in radians (fixed; 0 makes F1 and
      F2 point the same way so that both oppose F3).
    breakaway: model Barrett's TorqueSwitch: when a proximal link stalls
      against an object while its finger is commanded to close, the coupling
      releases and the distal link keeps closing. The task must then call
      :meth:`update_breakaway` before every physics substep.
  """

  def _build(self, name: str = "barrett_hand", spread: float = consts.DEFAULT_SPREAD,
             breakaway: bool = False):
    if not 0.0 <= spread <= math.pi / 2:
      raise ValueError(f"spread must lie in [0, pi/2] rad, got {spread!r}")
    self._breakaway_enabled = bool(breakaway)
    self._palm_site_id = PerModel(
        lambda physics: int(physics.bind(self._palm_site).element_id))
    self._breakaway_indices = PerModel(self._lookup_breakaway_indices)
    self._actuator_ids = PerModel(
        lambda physics: np.array(physics.bind(self._actuators).element_id))
    root = mjcf.RootElement(model=name)
    root.compiler.angle = "radian"
    self._mjcf_root = root
    root.default.geom.contype = _HAND_CONTYPE
    root.default.geom.conaffinity = _HAND_CONAFFINITY
    root.default.geom.friction = consts.SHELL_FRICTION
    root.default.joint.solreflimit = consts.LIMIT_SOLREF
    root.default.site.group = 4
    root.default.site.rgba = (0.1, 0.9, 0.1, 0.4)

    base = root.worldbody.add("body", name="hand_base")
    self._base = base
    shell_half_z = (consts.PALM_Z - consts.PALM_PAD_THICKNESS) / 2
    self._base_shell = base.add(
        "geom", name="base_shell", type="box",
        size=(consts.PALM_HALF_X, consts.PALM_HALF_Y, shell_half_z),
        pos=(0, 0, shell_half_z), mass=consts.HAND_BASE_MASS, rgba=_SHELL_RGBA)
    pad_z = consts.PALM_Z - consts.PALM_PAD_THICKNESS / 2
    self._palm_pad = base.add(
        "geom", name="palm_pad", type="box",
        size=(consts.PALM_HALF_X, consts.PALM_HALF_Y, consts.PALM_PAD_THICKNESS / 2),
        pos=(0, 0, pad_z), mass=0.0, friction=consts.PAD_FRICTION, rgba=_PAD_RGBA)
    palm_sensor_site = base.add(
        "site", name="palm_touch", type="box",
        size=(consts.PALM_HALF_X + 0.002, consts.PALM_HALF_Y + 0.002,
              consts.PALM_PAD_THICKNESS / 2 + 0.004),
        pos=(0, 0, pad_z + 0.002))
    self._palm_site = base.add("site", name="palm_centre", pos=(0, 0, consts.PALM_Z),
                               size=(0.005,), rgba=(1, 1, 0, 1))
    self._palm_corner_sites = [
        base.add("site", name=f"palm_corner_{i}", size=(0.004,),
                 pos=(sx * consts.PALM_HALF_X, sy * consts.PALM_HALF_Y, consts.PALM_Z))
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1)))]

    self._proximal_joints = []
    self._distal_joints = []
    self._fingertip_sites = []
    self._proximal_joint_sites = []
    self._distal_joint_sites = []
    self._inner_geoms = [self._palm_pad]
    self._outer_geoms = [self._base_shell]
    inner_sites = [palm_sensor_site]
    outer_sites = []
    self._actuators = []
    self._couplings = []

    for finger in consts.FINGER_NAMES:
      if finger == "f3":
        mount = base
        root_pos = (-consts.KNUCKLE_LENGTH, 0.0, consts.FINGER_JOINT_HEIGHT)
        root_quat = _quat_about((0, 0, 1), math.pi)
      else:
        side = 1.0 if finger == "f1" else -1.0
        mount = base.add(
            "body", name=f"{finger}_knuckle",
            pos=(0, side * consts.SPREAD_AXIS_OFFSET, consts.FINGER_JOINT_HEIGHT),
            quat=_quat_about((0, 0, 1), side * spread))
        # The knuckle sits inside the palm housing: mass only, no geometry.
        mount.add("inertial", pos=(consts.KNUCKLE_LENGTH / 2, 0, -0.01),
                  mass=consts.KNUCKLE_MASS, diaginertia=(3e-5, 6e-5, 6e-5))
        root_pos = (consts.KNUCKLE_LENGTH, 0.0, 0.0)
        root_quat = (1.0, 0.0, 0.0, 0.0)
      finger_parts = self._add_finger(mount, finger, root_pos, root_quat)
      inner_sites.extend(finger_parts["inner_sites"])
      outer_sites.extend(finger_parts["outer_sites"])

    self._inner_touch_sensors = [
        root.sensor.add("touch", name=f"{site.name}_force", site=site) for site in inner_sites]
    self._outer_touch_sensors = [
        root.sensor.add("touch", name=f"{site.name}_force", site=site) for site in outer_sites]
    # The palm's motion in the world frame: an object at rest in the hand moves
    # with it (the stable-grasp test measures the object's speed against it).
    self._palm_velocity_sensors = (
        root.sensor.add("framelinvel", name="palm_linear_velocity", objtype="site",
                        objname=self._palm_site),
        root.sensor.add("frameangvel", name="palm_angular_velocity", objtype="site",
                        objname=self._palm_site))
    self._hull_sites = (self._fingertip_sites + self._proximal_joint_sites
                        + self._distal_joint_sites + self._palm_corner_sites)
    self._coupling_indices = PerModel(self._lookup_coupling_indices)

  def _add_finger(self, mount, finger, pos, quat):
    """Adds one finger; its frame has the link along +x and the inner side +z."""
    proximal = mount.add("body", name=f"{finger}_proximal", pos=pos, quat=quat)
    # Closing turns the link from +x towards +z: a hinge about -y.
    proximal_joint = proximal.add(
        "joint", name=f"{finger}_proximal_joint", type="hinge", axis=(0, -1, 0),
        range=consts.PROXIMAL_RANGE, limited=True, damping=consts.FINGER_DAMPING,
        armature=consts.FINGER_ARMATURE)
    knuckle = proximal.add(
        "geom", name=f"{finger}_knuckle_shell", type="cylinder",
        size=(consts.KNUCKLE_RADIUS, consts.FINGER_HALF_WIDTH), quat=_quat_about((1, 0, 0), math.pi / 2),
        mass=0.0, rgba=_SHELL_RGBA)
    proximal_parts = self._add_link(proximal, f"{finger}_proximal", consts.PROXIMAL_LENGTH,
                                    consts.PROXIMAL_MASS, pad_start=consts.KNUCKLE_RADIUS)
    self._proximal_joint_sites.append(
        proximal.add("site", name=f"{finger}_proximal_joint_site", size=(0.004,)))

    distal = proximal.add("body", name=f"{finger}_distal", pos=(consts.PROXIMAL_LENGTH, 0, 0),
                          quat=_quat_about((0, -1, 0), consts.DISTAL_BEND))
    distal_joint = distal.add(
        "joint", name=f"{finger}_distal_joint", type="hinge", axis=(0, -1, 0),
        range=consts.DISTAL_RANGE, limited=True, damping=consts.FINGER_DAMPING,
        armature=consts.FINGER_ARMATURE)
    distal_parts = self._add_link(distal, f"{finger}_distal", consts.DISTAL_LENGTH,
                                  consts.DISTAL_MASS, pad_start=0.0)
    self._distal_joint_sites.append(
        distal.add("site", name=f"{finger}_distal_joint_site", size=(0.004,)))
    self._fingertip_sites.append(
        distal.add("site", name=f"{finger}_tip", size=(0.005,), rgba=(1, 1, 0, 1),
                   pos=(consts.DISTAL_LENGTH, 0, consts.FINGERTIP_OFFSET)))

    self._couplings.append(self._mjcf_root.equality.add(
        "joint", name=f"{finger}_coupling", joint1=distal_joint, joint2=proximal_joint,
        polycoef=(0, consts.DISTAL_COUPLING, 0, 0, 0), solref=consts.COUPLING_SOLREF))
    self._actuators.append(self._mjcf_root.actuator.add(
        "motor", name=f"{finger}_torque", joint=proximal_joint, ctrllimited=True,
        ctrlrange=(-consts.MAX_FINGER_TORQUE, consts.MAX_FINGER_TORQUE),
        forcelimited=True, forcerange=(-consts.MAX_FINGER_TORQUE, consts.MAX_FINGER_TORQUE)))
    self._proximal_joints.append(proximal_joint)
    self._distal_joints.append(distal_joint)
    self._outer_geoms.append(knuckle)
    self._inner_geoms.extend([proximal_parts["pad"], distal_parts["pad"]])
    self._outer_geoms.extend([proximal_parts["shell"], distal_parts["shell"]])
    return {"inner_sites": [proximal_parts["pad_site"], distal_parts["pad_site"]],
            "outer_sites": [proximal_parts["shell_site"], distal_parts["shell_site"]]}

  def _add_link(self, body, name, length, mass, pad_start):
    """A link along +x: an outer shell and a thin inner pad on its +z face."""
    hw, ht, pad = consts.FINGER_HALF_WIDTH, consts.FINGER_HALF_THICKNESS, consts.FINGER_PAD_THICKNESS
    shell_half_z = ht - pad / 2
    shell = body.add("geom", name=f"{name}_shell", type="box",
                     size=(length / 2, hw, shell_half_z), pos=(length / 2, 0, -pad / 2),
                     mass=mass, rgba=_SHELL_RGBA)
    pad_half_x = (length - pad_start) / 2
    pad_geom = body.add("geom", name=f"{name}_pad", type="box",
                        size=(pad_half_x, hw, pad / 2), pos=(pad_start + pad_half_x, 0, ht - pad / 2),
                        mass=0.0, friction=consts.PAD_FRICTION, rgba=_PAD_RGBA)
    # Sensing volumes: the pad zone reaches a little beyond the pad surface
    # (contact points lie between the touching surfaces); the shell zone
    # covers the back and the sides of the link below the pad.
    pad_site = body.add("site", name=f"{name}_pad_touch", type="box",
                        size=(pad_half_x + 0.001, hw + 0.002, pad / 2 + 0.004),
                        pos=(pad_start + pad_half_x, 0, ht - pad / 2 + 0.002))
    shell_site = body.add("site", name=f"{name}_shell_touch", type="box",
                          size=(length / 2 + 0.003, hw + 0.003, shell_half_z + 0.001),
                          pos=(length / 2, 0, -pad / 2 - 0.003), rgba=(0.9, 0.1, 0.1, 0.3))
    return {"shell": shell, "pad": pad_geom, "pad_site": pad_site, "shell_site": shell_site}

  def _build_observables(self):
    return BarrettHandObservables(self)

  # Accessors.

  @property
  def mjcf_model(self):
    return self._mjcf_root

  @property
  def root_body(self):
    return self._base

  @property
  def actuators(self):
    """Finger base torque motors, F1, F2, F3 (±2 N m, negative opens)."""
    return tuple(self._actuators)

  @property
  def proximal_joints(self):
    return tuple(self._proximal_joints)

  @property
  def distal_joints(self):
    return tuple(self._distal_joints)

  @property
  def palm_site(self):
    """Palm centre; its +z axis is the palm normal."""
    return self._palm_site

  @property
  def fingertip_sites(self):
    """Fingertips F1, F2, F3; each site's +z axis is the inward normal."""
    return tuple(self._fingertip_sites)

  @property
  def grasp_keypoint_sites(self):
    """The four hand key points of r_distTips and r_vector: three tips and the palm."""
    return tuple(self._fingertip_sites) + (self._palm_site,)

  @property
  def hull_sites(self):
    """Convex-hull vertices: 3 tips, 3 proximal and 3 distal joints, 4 palm corners."""
    return tuple(self._hull_sites)

  @property
  def inner_geoms(self):
    """Palm-side pads: contacts with these count as n_con."""
    return tuple(self._inner_geoms)

  @property
  def outer_geoms(self):
    """Backs of links, knuckles and the hand base: contacts count as n_c."""
    return tuple(self._outer_geoms)

  @property
  def inner_touch_sensors(self):
    """Palm, then proximal and distal pad of F1, F2, F3 (7 sensors, newtons)."""
    return tuple(self._inner_touch_sensors)

  @property
  def outer_touch_sensors(self):
    return tuple(self._outer_touch_sensors)

  @property
  def palm_velocity_sensors(self):
    """(linear, angular) velocity of the palm site in the world frame (3-D each)."""
    return self._palm_velocity_sensors

  @property
  def couplings(self):
    return tuple(self._couplings)

  @property
  def breakaway_enabled(self):
    return self._breakaway_enabled

  # Physics helpers.

  def set_finger_angles(self, physics, proximal):
    """Sets the proximal angles and the coupled distal angles, velocities zero."""
    proximal = np.clip(np.asarray(proximal, dtype=float), *consts.PROXIMAL_RANGE)
    physics.bind(self._proximal_joints).qpos = proximal
    physics.bind(self._distal_joints).qpos = np.clip(
        proximal * consts.DISTAL_COUPLING, *consts.DISTAL_RANGE)
    physics.bind(self._proximal_joints).qvel = 0.0
    physics.bind(self._distal_joints).qvel = 0.0

  def finger_actuator_ids(self, physics):
    """Actuator ids of the three finger base torques, in finger order."""
    return self._actuator_ids(physics)

  def set_finger_torques(self, physics, torques):
    """Commands the three finger base torques, N m (the actuators clip them)."""
    # Through mjData: a bound write would mark the physics dirty and make the
    # next bound read re-run mj_forward.
    physics.data.ctrl[self._actuator_ids(physics)] = torques

  def palm_yaw(self, physics):
    """Heading of the palm normal about world z, rad, as a (1,) array."""
    # Row-major site frame: the normal (local z) is elements 2, 5, 8. Read
    # from mjData directly (a bound read would re-run mj_forward whenever a
    # bound write marked the physics dirty).
    xmat = physics.data.site_xmat[self._palm_site_id(physics)]
    return np.array([math.atan2(xmat[5], xmat[2])])

  def reset_coupling(self, physics):
    """Re-engages every coupling with no offset (call at episode start)."""
    ids = self._coupling_indices(physics)
    physics.data.eq_active[ids] = 1
    physics.model.eq_data[ids, 0] = 0.0

  def update_breakaway(self, physics):
    """One TorqueSwitch update; call before every physics substep.

    A finger whose proximal link stalls below the joint limit while closing
    with at least half the maximum torque slips its clutch: the coupling is
    released and the distal joint receives the finger's torque, reduced by the
    1:3 coupling ratio. When the finger is commanded to open again the
    coupling re-engages at the current distal offset (no snap).
    """
    if not self._breakaway_enabled:
      return
    # Through mjData and ids looked up once: a bound write (qfrc_applied)
    # would mark the physics dirty and make the next bound read re-run
    # mj_forward at every substep.
    index = self._breakaway_indices(physics)
    data, model = physics.data, physics.model
    ids = index["couplings"]
    torque = data.ctrl[index["actuators"]]
    q_prox = data.qpos[index["proximal_qpos"]]
    qd_prox = data.qvel[index["proximal_dof"]]
    # Touch on each proximal link, inner pad plus outer shell.
    touching = (data.sensordata[index["proximal_inner"]]
                + data.sensordata[index["proximal_outer"]]) > 0.0
    for i, eq_id in enumerate(ids):
      if data.eq_active[eq_id]:
        stalled = (torque[i] >= consts.BREAKAWAY_TORQUE_FRACTION * consts.MAX_FINGER_TORQUE
                   and abs(qd_prox[i]) < consts.BREAKAWAY_STALL_SPEED
                   and q_prox[i] < consts.PROXIMAL_RANGE[1] - 0.05
                   and touching[i])
        if stalled:
          data.eq_active[eq_id] = 0
      elif torque[i] <= 0.0:
        model.eq_data[eq_id, 0] = (data.qpos[index["distal_qpos"][i]]
                                   - consts.DISTAL_COUPLING * q_prox[i])
        data.eq_active[eq_id] = 1
    released = data.eq_active[ids] == 0
    data.qfrc_applied[index["distal_dof"]] = np.where(released, consts.DISTAL_COUPLING * torque,
                                                      0.0)

  def _lookup_breakaway_indices(self, physics):
    def ids(elements):
      return np.array(physics.bind(list(elements)).element_id)
    sensor_adr = physics.model.sensor_adr
    # Sensors: palm, then (proximal pad, distal pad) per finger (inner);
    # (proximal, distal) shell per finger (outer). Touch sensors are 1-D.
    inner = ids(self._inner_touch_sensors[1 + 2 * i] for i in range(3))
    outer = ids(self._outer_touch_sensors[2 * i] for i in range(3))
    return {
        "couplings": self._coupling_indices(physics),
        "actuators": self._actuator_ids(physics),
        "proximal_qpos": np.array(physics.bind(self._proximal_joints).qposadr),
        "proximal_dof": np.array(physics.bind(self._proximal_joints).dofadr),
        "distal_qpos": np.array(physics.bind(self._distal_joints).qposadr),
        "distal_dof": np.array(physics.bind(self._distal_joints).dofadr),
        "proximal_inner": sensor_adr[inner], "proximal_outer": sensor_adr[outer],
    }

  def _lookup_coupling_indices(self, physics):
    return np.array([physics.model.name2id(eq.full_identifier, "equality")
                     for eq in self._couplings])


class BarrettHandObservables(composer.Observables):
  """Hand state; disabled until a task enables what it needs."""

  @composer.observable
  def proximal_joint_pos(self):
    """The three finger base joint angles (the paper's q), rad."""
    return observable.MJCFFeature("qpos", self._entity.proximal_joints)

  @composer.observable
  def distal_joint_pos(self):
    return observable.MJCFFeature("qpos", self._entity.distal_joints)

  @composer.observable
  def proximal_joint_vel(self):
    return observable.MJCFFeature("qvel", self._entity.proximal_joints)

  @composer.observable
  def fingertip_pos(self):
    """World positions of the three fingertips, (3, 3) m."""
    return observable.MJCFFeature("xpos", self._entity.fingertip_sites)

  @composer.observable
  def palm_pos(self):
    return observable.MJCFFeature("xpos", self._entity.palm_site)

  @composer.observable
  def hand_yaw(self):
    """Heading of the palm normal about world z (the paper's theta), rad."""
    return observable.Generic(self._entity.palm_yaw)

  @composer.observable
  def inner_contact_forces(self):
    """Contact force magnitudes on palm and finger pads (the paper's F), N."""
    return observable.MJCFFeature("sensordata", self._entity.inner_touch_sensors)

  @composer.observable
  def outer_contact_forces(self):
    return observable.MJCFFeature("sensordata", self._entity.outer_touch_sensors)

  @composer.observable
  def finger_torques(self):
    """Applied finger base torques (after the ±2 N m clip), N m."""
    return observable.MJCFFeature("force", self._entity.actuators)
