"""A floating hand mount: x, y, z slides and a yaw hinge, no arm.

Same action interface as the arm (the controller writes joint set-points of PD
servos), without the arm's inverse kinematics, links and self-collisions: for
fast training. Differences from the arm are listed in docs/physics.md.
"""

from __future__ import annotations

from dm_control import mjcf

from graspsuite.entities.mount import ServoMount

# Carriage masses: 2 kg in all, about the Panda's effective end-point mass
# near the ground in the workspace (the hand then moves with similar inertia).
_CARRIAGE_MASS = 0.5
# Slide servos: kp 2e4 N/m keeps the 1 kg hand plus a 0.93 kg object within
# 1 mm of its height set-point; kv 600 N s/m is about critical damping for the
# 3-4 kg carried. Yaw servo: 300 N m/rad, 6 N m s/rad for the hand's ~0.02
# kg m^2 about the yaw axis.
_SLIDE_KP, _SLIDE_KV = 2.0e4, 600.0
_YAW_KP, _YAW_KV = 300.0, 6.0
# Force limits of the servos, about what a Panda exerts at its end point.
_SLIDE_FORCE_LIMIT = 150.0  # N
_YAW_TORQUE_LIMIT = 12.0  # N m, the Panda wrist's torque limit
# Travel of the slides, m: covers the arm's workspace in front of the base.
_SLIDE_RANGES = ((-1.0, 1.0), (-1.0, 1.0), (0.0, 0.6))
_SPEED_LIMITS = (1.5, 1.5, 1.5, 2.61)
# Hand frame at yaw 0: hand z (palm normal) along world x, hand y (the F1/F2
# offset) along world z, hand x along world y: a 120 deg turn about (1,1,1).
_HAND_QUAT = (0.5, 0.5, 0.5, 0.5)


# A yaw stop like the Panda wrist's, rad from the hand's home heading: the
# arm turns the hand by 3.73 rad either way with the palm near its base
# (0.36 m out) before joint 7 (+-2.897 rad) stops it, and by about 2.7 rad
# with the palm 0.75 m out (docs/physics.md); 2.5 rad stays inside both.
WRIST_YAW_RANGE = (-2.5, 2.5)


class FloatingMount(ServoMount):
  """A Cartesian x-y-z carriage with a yaw joint carrying the hand.

  Args:
    yaw_range: (low, high) rad that the yaw joint stops at (the controller
      holds the hand there, as the arm's IK holds a joint at its limit) and,
      as the arm's joints, where an episode ends with a joint-limit failure
      (:attr:`stop_joints`), e.g. :data:`WRIST_YAW_RANGE`; None: the hand
      turns without end.
  """

  def _build(self, name: str = "floating_mount", yaw_range=None):
    root = mjcf.RootElement(model=name)
    root.compiler.angle = "radian"
    self._mjcf_root = root
    body = root.worldbody
    self._init_servos()
    specs = [("x", "slide", (1, 0, 0), _SLIDE_RANGES[0]),
             ("y", "slide", (0, 1, 0), _SLIDE_RANGES[1]),
             ("z", "slide", (0, 0, 1), _SLIDE_RANGES[2]),
             ("yaw", "hinge", (0, 0, 1), None if yaw_range is None else tuple(yaw_range))]
    if yaw_range is not None and not (len(yaw_range) == 2 and yaw_range[0] < 0 < yaw_range[1]):
      raise ValueError(f"yaw_range must be (low, high) around the home heading 0, got "
                       f"{yaw_range!r}")
    for i, (axis_name, kind, axis, limits) in enumerate(specs):
      body = body.add("body", name=f"carriage_{axis_name}", gravcomp=1.0)
      joint_kwargs = dict(name=axis_name, type=kind, axis=axis, armature=0.01)
      if limits is not None:
        joint_kwargs.update(range=limits, limited=True)
      joint = body.add("joint", **joint_kwargs)
      # Invisible, non-colliding mass of the carriage stage.
      body.add("inertial", pos=(0, 0, 0), mass=_CARRIAGE_MASS, diaginertia=(1e-3, 1e-3, 1e-3))
      if kind == "slide":
        self._add_servo(joint, axis_name, _SLIDE_KP, _SLIDE_KV, _SPEED_LIMITS[i], limits,
                        force=_SLIDE_FORCE_LIMIT)
      else:
        self._add_servo(joint, axis_name, _YAW_KP, _YAW_KV, _SPEED_LIMITS[i], limits,
                        force=_YAW_TORQUE_LIMIT, stop=limits is not None)
    self._geoms = []  # No collision geometry: no self-collision possible.
    self._attachment_site = body.add("site", name="hand_mount", quat=_HAND_QUAT, size=(0.01,),
                                     group=4)
    self._yaw_body = body

  @property
  def yaw_body(self):
    return self._yaw_body
