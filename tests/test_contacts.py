"""Contact counts between geom groups: the compiled loop against a plain one."""

import numpy as np

from graspsuite.tasks.contacts import count_contacts, count_touching_geoms, geom_mask
from tests.conftest import make_world


def test_contact_counts_match_a_loop_over_mujoco_contacts():
  env, task = make_world("arm")
  physics = env.physics
  task.place_hand(physics, (0.5, 0.0), 0.0)
  physics.forward()
  mask = np.zeros(physics.model.ngeom, dtype=bool)
  mask[::2] = True
  other = ~mask
  contacts = physics.data.contact
  assert len(contacts.geom1) >= 4  # the cube rests on the floor at least
  expected = sum(1 for g1, g2 in zip(contacts.geom1, contacts.geom2)
                 if (mask[g1] and other[g2]) or (mask[g2] and other[g1]))
  assert count_contacts(physics, mask, other) == expected
  everything = np.ones(physics.model.ngeom, dtype=bool)
  assert count_contacts(physics, everything, everything) == len(contacts.geom1)


def test_touching_geoms_count_each_geom_once_and_only_from_the_other_group():
  env, task = make_world("arm")
  physics = env.physics
  task.place_hand(physics, (0.5, 0.0), 0.0)
  physics.forward()
  contacts = physics.data.contact
  floor_and_prop = np.zeros(physics.model.ngeom, dtype=bool)
  prop = geom_mask(physics, task.prop.geoms)
  # The resting cube touches the floor at several points but is one geom.
  floor = np.zeros(physics.model.ngeom, dtype=bool)
  floor[[g for pair in zip(contacts.geom1, contacts.geom2) for g in pair if not prop[g]]] = True
  assert count_contacts(physics, floor, prop) >= 4
  assert count_touching_geoms(physics, floor, prop) == 1
  floor_and_prop[:] = floor | prop
  # Geoms of b that touch a: with a == b == everything, every geom in a contact.
  touching = {g for pair in zip(contacts.geom1, contacts.geom2) for g in pair}
  assert count_touching_geoms(physics, floor_and_prop, floor_and_prop) == len(touching)
