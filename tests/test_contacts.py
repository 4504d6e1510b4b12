"""Contact counts between geom groups: the compiled loop against a plain one."""

import numpy as np

from graspsuite.tasks.contacts import count_contacts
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
