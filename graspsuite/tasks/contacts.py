"""Contact counts between groups of geoms, from MuJoCo's contact arrays.

A group is a boolean mask over the model's geoms. Two ways of counting:
:func:`count_contacts` counts MuJoCo contact points (a flat pad pressed on a
cube face makes up to four), :func:`count_touching_geoms` counts the geoms
of one group that touch the other group at least once (each pad once,
however many points it makes). The loop over the active
contacts is compiled (numba): it replaces a handful of NumPy mask operations
whose per-call overhead exceeded the counting itself.
"""

from __future__ import annotations

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)


@numba.njit(cache=True)
def _count(geom1, geom2, mask_a, mask_b):
  count = 0
  for i in range(geom1.shape[0]):
    first, second = geom1[i], geom2[i]
    if (mask_a[first] and mask_b[second]) or (mask_a[second] and mask_b[first]):
      count += 1
  return count


@numba.njit(cache=True)
def _count_touching(geom1, geom2, mask_a, mask_b):
  touched = np.zeros(mask_b.shape[0], dtype=np.bool_)
  count = 0
  for i in range(geom1.shape[0]):
    first, second = geom1[i], geom2[i]
    if mask_a[first] and mask_b[second] and not touched[second]:
      touched[second] = True
      count += 1
    if mask_a[second] and mask_b[first] and not touched[first]:
      touched[first] = True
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


def count_touching_geoms(physics, mask_a, mask_b):
  """Geoms of group ``b`` in contact with any geom of group ``a`` (each counted once)."""
  contact = physics.data.ptr.contact
  return _count_touching(contact.geom1, contact.geom2, mask_a, mask_b)
