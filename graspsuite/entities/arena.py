"""The scene: ground, lights, and the front, side and top cameras."""

from __future__ import annotations

import numpy as np
from dm_control import composer

# Ground friction 0.5, the same as the props (MuJoCo takes the larger of two
# geoms' frictions): wood or plastic on a wooden table.
GROUND_FRICTION = (0.5, 0.005, 0.0001)
GROUND_HALF_SIZE = 2.0  # m; the workspace spans well under 1 m around the arm.

# Cameras look at the object workspace centre in front of the arm, raised
# half the 0.2 m lift so that both the grasp on the ground and the lifted
# hand stay in view.
WORKSPACE_CENTRE = (0.55, 0.0, 0.05)
CAMERA_TARGET = (0.55, 0.0, 0.13)
# Camera positions; each looks at CAMERA_TARGET (top: at the workspace centre).
CAMERAS = {
    "front": (1.45, 0.0, 0.55),
    "side": (0.55, -1.15, 0.50),
    "top": (0.56, 0.0, 1.25),
}


def look_at_xyaxes(position, target, up=(0.0, 0.0, 1.0)):
  """MuJoCo ``xyaxes`` of a camera at ``position`` looking at ``target``."""
  forward = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
  forward /= np.linalg.norm(forward)
  up = np.asarray(up, dtype=float)
  if abs(forward @ up) > 0.999:  # Looking straight down: image top is +x.
    up = np.array([1.0, 0.0, 0.0])
  right = np.cross(forward, up)
  right /= np.linalg.norm(right)
  return tuple(np.concatenate([right, np.cross(right, forward)]))


class GraspArena(composer.Arena):
  """A flat ground with a grid texture, two lights and three fixed cameras."""

  def _build(self, name: str = "arena"):
    super()._build(name=name)
    root = self._mjcf_root
    # Physics options of the world. Elliptic friction cones (composer's
    # default) hold grasps without creep; impratio 10 stiffens tangential
    # friction so a held object does not slide slowly out of the hand; noslip
    # iterations are not needed with it and cost a third of the step time.
    root.option.timestep = 0.002
    root.option.integrator = "implicitfast"
    root.option.cone = "elliptic"
    root.option.impratio = 10
    root.option.noslip_iterations = 0
    root.visual.headlight.ambient = (0.35, 0.35, 0.35)
    root.visual.headlight.diffuse = (0.5, 0.5, 0.5)
    root.visual.map.znear = 0.01
    root.visual.quality.shadowsize = 2048
    root.asset.add("texture", name="skybox", type="skybox", builtin="gradient",
                   rgb1=(0.75, 0.82, 0.9), rgb2=(0.2, 0.25, 0.3), width=256, height=256)
    grid = root.asset.add("texture", name="grid", type="2d", builtin="checker",
                          rgb1=(0.55, 0.55, 0.52), rgb2=(0.48, 0.48, 0.45), width=256, height=256)
    material = root.asset.add("material", name="ground", texture=grid, texrepeat=(8, 8),
                              reflectance=0.05)
    self._ground = root.worldbody.add(
        "geom", name="ground", type="plane", size=(GROUND_HALF_SIZE, GROUND_HALF_SIZE, 0.1),
        material=material, friction=GROUND_FRICTION)
    root.worldbody.add("light", name="key", pos=(0.8, -0.6, 2.0), dir=(-0.2, 0.3, -1),
                       directional=False, castshadow=True, diffuse=(0.6, 0.6, 0.6))
    root.worldbody.add("light", name="fill", pos=(-0.5, 0.8, 2.0), dir=(0.5, -0.4, -1),
                       castshadow=False, diffuse=(0.3, 0.3, 0.3))
    self._cameras = {
        name: root.worldbody.add("camera", name=name, pos=pos, fovy=45,
                                 xyaxes=look_at_xyaxes(
                                     pos, WORKSPACE_CENTRE if name == "top" else CAMERA_TARGET))
        for name, pos in CAMERAS.items()}

  @property
  def ground(self):
    return self._ground

  @property
  def cameras(self):
    """Fixed cameras by name: front, side, top."""
    return dict(self._cameras)
