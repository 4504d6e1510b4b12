"""Contact counts between groups of geoms, from MuJoCo's contact arrays.

A group is a boolean mask over the model's geoms. The loop over the active
contacts is compiled (numba): it replaces a handful of NumPy mask operations
whose per-call overhead exceeded the counting itself.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _count(geom1, geom2, mask_a, mask_b):
  count = 0
  for i in range(geom1.shape[0]):
    first, second = geom1[i], geom2[i]
    if (mask_a[first] and mask_b[second]) or (mask_a[second] and mask_b[first]):
      count += 1
  return count


def geom_mask(physics, geoms):
  """Boolean mask (ngeom,) of the given MJCF geom elements."""
  mask = np.zeros(physics.model.ngeom, dtype=bool)
  geoms = list(geoms)
  if geoms:
    mask[physics.bind(geoms).element_id] = True
  return mask


def count_contacts(physics, mask_a, mask_b):
  """Active contacts with one geom in group ``a`` and the other in group ``b``."""
  contact = physics.data.ptr.contact
  return _count(contact.geom1, contact.geom2, mask_a, mask_b)
