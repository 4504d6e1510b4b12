"""Graspable props: the training cube and primitive stand-ins for the YCB objects.

Every prop is a free body with a bounding box in its own frame, from which
:meth:`Prop.key_points` gives the paper's 27 geometry key points in the world.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from graspsuite import geometry

# Object-ground friction 0.5: wood or hard plastic on a wooden table (0.3-0.6).
PROP_FRICTION = (0.5, 0.005, 0.0001)
GRAVITY = 9.81  # m/s^2


def push_slide_estimate(force, duration, mass, friction=PROP_FRICTION[0]):
  """(slide distance m, peak speed m/s) of a block pushed along the ground:
  the push beats Coulomb friction for ``duration`` s, then friction stops it."""
  accel = force / mass - friction * GRAVITY
  speed = accel * duration
  return 0.5 * accel * duration ** 2 + speed ** 2 / (2 * friction * GRAVITY), speed


@dataclasses.dataclass(frozen=True)
class PropSpec:
  """A primitive prop: a MuJoCo geom type, its size, and its mass."""
  geom_type: str  # "box" or "cylinder"
  size: tuple  # MuJoCo geom size: box half extents, cylinder (radius, half height)
  mass: float  # kg
  rgba: tuple = (0.85, 0.55, 0.20, 1.0)
  ycb_id: str | None = None  # the YCB object this primitive stands in for

  @property
  def half_extents(self):
    if self.geom_type == "box":
      return tuple(self.size)
    radius, half_height = self.size
    return (radius, radius, half_height)


# The training cube: 7 cm of solid aluminium (2700 kg/m^3 x 0.07^3 m^3 =
# 0.926 kg). With floor friction 0.5 a 5 N push for 0.3 s slides it about
# 2.5 cm at a peak of 0.15 m/s, an 8 N push about 0.30 m at 1.12 m/s (see
# docs/physics.md): the 5 N push moves the cube and the 8 N one sends it just
# past the hand's 1 m/s, as the paper's dynamic rows describe. (The paper
# gives no mass; a 0.8 kg cube slid 0.47 m under 8 N and left the task's box
# in 61 of 100 trials with the hand held still: docs/tasks.md.) 7 cm fits
# between the closed proximal links (80 mm apart at 90 deg) with room to spare.
CUBE_SIDE = 0.07  # m
ALUMINIUM_DENSITY = 2700.0  # kg/m^3
CUBE = PropSpec("box", (CUBE_SIDE / 2,) * 3, round(ALUMINIUM_DENSITY * CUBE_SIDE ** 3, 3))

# YCB stand-ins, masses and sizes of Calli et al. 2015 (FACTS.md).
PRIMITIVE_PROPS = {
    "cube": CUBE,
    # 002 master chef can: 102 mm x 140 mm, 0.414 kg.
    "cylinder": PropSpec("cylinder", (0.051, 0.070), 0.414, (0.2, 0.4, 0.8, 1), "002_master_chef_can"),
    # 005 tomato soup can: 68 mm x 102 mm, 0.349 kg.
    "can": PropSpec("cylinder", (0.034, 0.051), 0.349, (0.8, 0.2, 0.2, 1), "005_tomato_soup_can"),
    # 006 mustard bottle: 58 x 96 x 191 mm bounding box, 0.603 kg.
    "mustard_bottle": PropSpec("box", (0.029, 0.048, 0.0955), 0.603, (0.95, 0.85, 0.1, 1),
                               "006_mustard_bottle"),
    # 036 wood block: 89 x 90 x 206 mm, 0.729 kg.
    "wood_block": PropSpec("box", (0.0445, 0.045, 0.103), 0.729, (0.7, 0.5, 0.3, 1),
                           "036_wood_block"),
}
PROP_NAMES = tuple(PRIMITIVE_PROPS)


class Prop(composer.Entity):
  """Base class: a body with a bounding box, a centre site and a velocity sensor.

  Subclasses call :meth:`_finish_build` with the bounding box (centre offset
  and half extents in the body frame) once their geoms exist.
  """

  def _finish_build(self, bbox_offset, half_extents, mass, collision_bottom=None):
    """Records the bounding box; ``collision_bottom`` is the lowest point of the
    collision shape in the body frame (default: the bottom of the box)."""
    self._bbox_offset = np.asarray(bbox_offset, dtype=float)
    if collision_bottom is None:
      collision_bottom = self._bbox_offset[2] - np.asarray(half_extents, dtype=float)[2]
    self._collision_bottom = float(collision_bottom)
    self._half_extents = np.asarray(half_extents, dtype=float)
    self._mass = float(mass)
    self._centre_site = self._body.add("site", name="centre", pos=self._bbox_offset,
                                       size=(0.005,), group=4)
    self._velocity_sensor = self._mjcf_root.sensor.add(
        "framelinvel", name="linear_velocity", objtype="site", objname=self._centre_site)

  def _build_observables(self):
    return PropObservables(self)

  # Accessors.

  @property
  def mjcf_model(self):
    return self._mjcf_root

  @property
  def root_body(self):
    return self._body

  @property
  def geoms(self):
    """Collision geoms of the prop (used for contact counting)."""
    return tuple(self._collision_geoms)

  @property
  def half_extents(self):
    """Half sizes of the bounding box along the body axes, m."""
    return self._half_extents.copy()

  @property
  def bbox_offset(self):
    """Bounding-box centre in the body frame, m."""
    return self._bbox_offset.copy()

  @property
  def mass(self):
    return self._mass

  @property
  def resting_height(self):
    """Height of the body origin when the prop stands upright on the ground."""
    return -self._collision_bottom

  @property
  def centre_site(self):
    return self._centre_site

  @property
  def velocity_sensor(self):
    return self._velocity_sensor

  # Physics helpers.

  def key_points(self, physics):
    """The 27 key points of the bounding box in the world frame, (27, 3)."""
    body = physics.bind(self._body)
    return self.key_points_at(body.xpos, body.xmat)

  def key_points_at(self, body_position, body_xmat):
    """The 27 key points for a body pose (position, row-major 3x3 rotation)."""
    return geometry.offset_box_key_points(
        np.asarray(body_position, dtype=float),
        np.ascontiguousarray(body_xmat, dtype=float).reshape(3, 3), self._bbox_offset,
        self._half_extents)

  def bounding_box(self, physics):
    """(centre, rotation, half_extents) of the bounding box in the world frame."""
    body = physics.bind(self._body)
    rotation = body.xmat.reshape(3, 3).copy()
    return body.xpos + rotation @ self._bbox_offset, rotation, self._half_extents.copy()


class PrimitiveProp(Prop):
  """A prop made of one primitive geom, from a :class:`PropSpec`."""

  def _build(self, spec: PropSpec = CUBE, name: str = "prop"):
    if spec.geom_type not in ("box", "cylinder"):
      raise ValueError(f"geom_type must be 'box' or 'cylinder', got {spec.geom_type!r}")
    if spec.mass <= 0 or min(spec.size) <= 0:
      raise ValueError(f"prop mass and size must be positive, got {spec.mass}, {spec.size}")
    self._spec = spec
    self._mjcf_root = mjcf.RootElement(model=name)
    self._body = self._mjcf_root.worldbody.add("body", name="body")
    geom = self._body.add("geom", name="geom", type=spec.geom_type, size=spec.size,
                          mass=spec.mass, friction=PROP_FRICTION, rgba=spec.rgba)
    self._collision_geoms = [geom]
    self._finish_build(np.zeros(3), spec.half_extents, spec.mass)

  @property
  def spec(self):
    return self._spec


def make_prop(name: str = "cube", ycb_root=None) -> Prop:
  """A prop by name; with ``ycb_root`` the YCB props use the real meshes.

  Args:
    name: one of :data:`PROP_NAMES`.
    ycb_root: a folder holding YCB objects (``<id>/google_16k/textured.obj``
      or ``<id>/textured.obj`` with optional ``contact*.stl``). The cube has
      no mesh and ignores it.
  """
  if name not in PRIMITIVE_PROPS:
    raise ValueError(f"unknown prop {name!r}; valid props: {', '.join(PROP_NAMES)}")
  spec = PRIMITIVE_PROPS[name]
  if ycb_root is not None and spec.ycb_id is not None:
    from graspsuite.entities.ycb_mesh import YcbMeshProp  # pylint: disable=import-outside-toplevel
    return YcbMeshProp(ycb_root=ycb_root, object_id=spec.ycb_id, mass=spec.mass, name=name)
  return PrimitiveProp(spec=spec, name=name)


class PropObservables(composer.Observables):
  """Privileged prop state (true pose and velocity); disabled by default."""

  @composer.observable
  def position(self):
    return observable.MJCFFeature("xpos", self._entity.centre_site)

  @composer.observable
  def orientation(self):
    return observable.MJCFFeature("xquat", self._entity.root_body)

  @composer.observable
  def linear_velocity(self):
    return observable.MJCFFeature("sensordata", self._entity.velocity_sensor)

  @composer.observable
  def key_points(self):
    return observable.Generic(self._entity.key_points)
