"""YCB mesh props: both folder layouts, clear errors, and the real meshes."""

import struct

import numpy as np
import pytest

from graspsuite.entities import props
from graspsuite.entities.ycb_mesh import YcbMeshProp, find_ycb_files
from tests.conftest import SHARED_YCB, make_world, step

# A 6 x 4 x 10 cm box, offset from its origin, as OBJ and as binary STL.
_LOW, _HIGH = np.array([0.01, -0.02, 0.0]), np.array([0.07, 0.02, 0.10])
_CORNERS = np.array([[x, y, z] for x in (_LOW[0], _HIGH[0]) for y in (_LOW[1], _HIGH[1])
                     for z in (_LOW[2], _HIGH[2])])
_FACES = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
          (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]


def _write_obj(path):
  lines = [f"v {x} {y} {z}" for x, y, z in _CORNERS]
  lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in _FACES]
  path.parent.mkdir(parents=True, exist_ok=True)
  path.write_text("\n".join(lines) + "\n")


def _write_stl(path):
  data = bytearray(80) + struct.pack("<I", len(_FACES))
  for face in _FACES:
    data += struct.pack("<3f", 0, 0, 0)
    for index in face:
      data += struct.pack("<3f", *_CORNERS[index])
    data += struct.pack("<H", 0)
  path.write_bytes(bytes(data))


@pytest.mark.parametrize("layout", ["official", "flat"])
def test_tiny_mesh_prop_loads_rests_and_gives_its_bounding_box(tmp_path, layout):
  if layout == "official":
    _write_obj(tmp_path / "999_box" / "google_16k" / "textured.obj")
  else:
    _write_obj(tmp_path / "999_box" / "textured.obj")
    _write_stl(tmp_path / "999_box" / "contact0.stl")
  prop = YcbMeshProp(ycb_root=tmp_path, object_id="999_box", mass=0.3)
  assert len(prop.contact_paths) == (1 if layout == "flat" else 0)
  np.testing.assert_allclose(prop.half_extents, (_HIGH - _LOW) / 2)
  np.testing.assert_allclose(prop.bbox_offset, (_HIGH + _LOW) / 2)
  env, task = make_world("floating", prop=prop)
  physics = env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  assert physics.bind(prop.root_body).mass == pytest.approx(0.3)
  step(env, np.zeros(6), 25)
  points = prop.key_points(physics)
  # Standing on the ground: the lowest key points at z = 0 (within contact softness).
  assert points[:, 2].min() == pytest.approx(0.0, abs=2e-3)
  assert points[:, 2].max() == pytest.approx(0.10, abs=2e-3)


def test_missing_mesh_names_the_paths_it_tried(tmp_path):
  (tmp_path / "006_mustard_bottle").mkdir()
  with pytest.raises(FileNotFoundError, match="google_16k/textured.obj"):
    find_ycb_files(tmp_path, "006_mustard_bottle")
  with pytest.raises(FileNotFoundError, match="does not exist"):
    props.make_prop("can", ycb_root=tmp_path / "nowhere")


def test_unreadable_meshes_raise_clear_errors(tmp_path):
  folder = tmp_path / "998_bad"
  folder.mkdir()
  (folder / "textured.obj").write_text("this is not a mesh\n")
  with pytest.raises(ValueError, match="fewer than 4 vertices"):
    YcbMeshProp(ycb_root=tmp_path, object_id="998_bad", mass=0.1)
  _write_obj(folder / "textured.obj")
  (folder / "contact0.stl").write_bytes(b"garbage")
  with pytest.raises(ValueError, match="contact0.stl"):
    YcbMeshProp(ycb_root=tmp_path, object_id="998_bad", mass=0.1)


@pytest.mark.skipif(not SHARED_YCB.is_dir(), reason="no YCB meshes in ../shared/ycb")
@pytest.mark.parametrize("name, height", [("cylinder", 0.140), ("can", 0.102),
                                          ("mustard_bottle", 0.191), ("wood_block", 0.206)])
def test_real_ycb_meshes_load_with_published_mass_and_height(name, height):
  prop = props.make_prop(name, ycb_root=SHARED_YCB)
  assert isinstance(prop, YcbMeshProp)
  assert 2 * prop.half_extents[2] == pytest.approx(height, abs=0.003)
  env, task = make_world("floating", prop=prop)
  physics = env.physics
  task.place_hand(physics, (0.2, -0.5), 0.0)
  task.place_prop(physics, (0.5, 0.0), 0.0)
  physics.forward()
  assert physics.bind(prop.root_body).mass == pytest.approx(props.PRIMITIVE_PROPS[name].mass)
  step(env, np.zeros(6), 50)
  # It stands: upright, its collision shape on the ground, at rest.
  body = physics.bind(prop.root_body)
  assert body.xmat.reshape(3, 3)[2, 2] > 0.99
  assert body.xpos[2] == pytest.approx(prop.resting_height, abs=0.003)
  assert np.linalg.norm(physics.bind(prop.velocity_sensor).sensordata) < 0.01
