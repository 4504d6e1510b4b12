"""YCB objects from the user's own copy of the YCB meshes.

Two folder layouts are accepted for an object id such as ``006_mustard_bottle``:

* the official download: ``<root>/<id>/google_16k/textured.obj``
  (collision: the visual mesh, convexified by MuJoCo);
* a flat folder: ``<root>/<id>/textured.obj`` with optional ``contact*.stl``
  pieces whose convex hulls form the collision shape.

Masses are set explicitly (the files carry none; density-derived masses are far off).
"""

from __future__ import annotations

import os
import pathlib
import struct

import numpy as np
from dm_control import mjcf

from graspsuite.entities.props import PROP_FRICTION, Prop

_LAYOUTS = ("google_16k/textured.obj", "textured.obj")


def find_ycb_files(ycb_root, object_id):
  """(visual OBJ, [collision STL, ...]) for an object, or FileNotFoundError."""
  root = pathlib.Path(os.path.expanduser(str(ycb_root)))
  if not root.is_dir():
    raise FileNotFoundError(f"YCB folder {str(root)!r} does not exist")
  tried = [root / object_id / layout for layout in _LAYOUTS]
  for visual in tried:
    if visual.is_file():
      contacts = sorted(visual.parent.glob("contact*.stl"))
      return visual, contacts
  raise FileNotFoundError(
      f"no mesh for YCB object {object_id!r}: tried " + ", ".join(str(p) for p in tried))


def read_obj_vertices(path):
  """Vertex positions (N, 3) of a Wavefront OBJ file."""
  path = pathlib.Path(path)
  try:
    text = path.read_text(errors="strict")
  except (OSError, UnicodeDecodeError) as error:
    raise ValueError(f"cannot read OBJ mesh {str(path)!r}: {error}") from error
  rows = [line.split()[1:4] for line in text.splitlines() if line.startswith("v ")]
  try:
    vertices = np.array(rows, dtype=float)
  except ValueError as error:
    raise ValueError(f"malformed vertex line in OBJ mesh {str(path)!r}") from error
  if vertices.ndim != 2 or vertices.shape[0] < 4 or vertices.shape[1] != 3:
    raise ValueError(f"OBJ mesh {str(path)!r} holds fewer than 4 vertices")
  return vertices


def read_stl_vertices(path):
  """Vertex positions (3 N, 3) of a binary or ASCII STL file."""
  path = pathlib.Path(path)
  try:
    data = path.read_bytes()
  except OSError as error:
    raise ValueError(f"cannot read STL mesh {str(path)!r}: {error}") from error
  if len(data) >= 84:
    (count,) = struct.unpack_from("<I", data, 80)
    if len(data) == 84 + 50 * count and count > 0:
      triangles = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                      ("a", "<u2")]), offset=84, count=count)
      return triangles["v"].reshape(-1, 3).astype(float)
  text = data.decode("ascii", errors="replace")
  rows = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
  if len(rows) < 3:
    raise ValueError(f"STL mesh {str(path)!r} is neither a valid binary nor an ASCII STL")
  return np.array(rows, dtype=float)


class YcbMeshProp(Prop):
  """A YCB object with its real mesh, a set mass and a box inertia."""

  def _build(self, ycb_root, object_id: str, mass: float, name: str | None = None):
    if mass <= 0:
      raise ValueError(f"mass must be positive, got {mass}")
    visual_path, contact_paths = find_ycb_files(ycb_root, object_id)
    vertices = read_obj_vertices(visual_path)
    # Reading every piece fails early, with the file's name, on a bad one.
    collision_vertices = [read_stl_vertices(p) for p in contact_paths] or [vertices]
    collision_bottom = min(v[:, 2].min() for v in collision_vertices)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    offset, half = (low + high) / 2, (high - low) / 2

    self._mjcf_root = mjcf.RootElement(model=name or object_id)
    self._body = self._mjcf_root.worldbody.add("body", name="body")
    # Box inertia of the bounding box about its centre: a solid-box estimate.
    diag = mass / 3.0 * np.array([half[1] ** 2 + half[2] ** 2, half[0] ** 2 + half[2] ** 2,
                                  half[0] ** 2 + half[1] ** 2])
    self._body.add("inertial", pos=offset, mass=mass, diaginertia=diag)
    visual_mesh = self._mjcf_root.asset.add("mesh", name="visual", file=str(visual_path))
    self._body.add("geom", name="visual", type="mesh", mesh=visual_mesh, contype=0,
                   conaffinity=0, group=1, mass=0.0, rgba=(0.8, 0.7, 0.5, 1))
    if contact_paths:
      collision_meshes = [self._mjcf_root.asset.add("mesh", name=f"contact{i}", file=str(p))
                          for i, p in enumerate(contact_paths)]
    else:
      collision_meshes = [visual_mesh]
    self._collision_geoms = [
        self._body.add("geom", name=f"collision{i}", type="mesh", mesh=mesh, group=3, mass=0.0,
                       friction=PROP_FRICTION, rgba=(0.5, 0.5, 0.5, 0.0))
        for i, mesh in enumerate(collision_meshes)]
    self._visual_path = visual_path
    self._contact_paths = tuple(contact_paths)
    self._finish_build(offset, half, mass, collision_bottom=collision_bottom)

  @property
  def visual_path(self):
    return self._visual_path

  @property
  def contact_paths(self):
    return self._contact_paths
