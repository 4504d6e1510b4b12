"""What the policy sees of the object: a noisy, partial view of its key points.

The paper trains on "only half of the geometry key points" with N(0, 0.02 m)
noise on each (section Robustness on Partial Visual Observation). Here the
visible half is the side facing the hand: the 13 of the 27 key points nearest
to the palm along the palm-to-object direction (ties by index), chosen anew
each control step, as a camera looking from the hand would see them. Each
visible point gets independent Gaussian noise every step; the geometry centre
is estimated as the mean of the visible, noisy points (it is biased towards
the hand by the partial view, as a real estimate from a one-sided point cloud
is; with the complete view it is unbiased).
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from graspsuite import numba_cache  # noqa: F401  (first: the kernels' cache stamp)
from graspsuite.geometry import NUM_KEY_POINTS

KEY_POINT_NOISE_STD = 0.02  # m (paper)
NUM_VISIBLE_KEY_POINTS = 13  # half of 27, rounded down


@dataclasses.dataclass(frozen=True)
class PerceptionSettings:
  """Observation of the object key points.

  Attributes:
    noise_std: standard deviation of the per-point position noise, m.
    partial_view: observe only the half facing the hand (else all 27).
    num_visible: how many key points the partial view holds.
  """
  noise_std: float = KEY_POINT_NOISE_STD
  partial_view: bool = True
  num_visible: int = NUM_VISIBLE_KEY_POINTS

  def __post_init__(self):
    if self.noise_std < 0:
      raise ValueError(f"noise_std must be >= 0, got {self.noise_std}")
    if not 1 <= self.num_visible <= NUM_KEY_POINTS:
      raise ValueError(f"num_visible must lie in [1, {NUM_KEY_POINTS}], got {self.num_visible}")


# The complete, noise-free view (the paper's reference point cloud).
COMPLETE_VIEW = PerceptionSettings(noise_std=0.0, partial_view=False)


@numba.njit(cache=True)
def visible_indices(key_points, viewpoint, num_visible):
  """Indices of the ``num_visible`` key points on the side facing ``viewpoint``
  (ascending; ties by index)."""
  centre = np.empty(3)
  for axis in range(3):
    centre[axis] = key_points[:, axis].mean()
  direction = centre - viewpoint
  norm = math.sqrt(direction[0] ** 2 + direction[1] ** 2 + direction[2] ** 2)
  if norm > 1e-9:
    direction /= norm
  else:
    direction[:] = 0.0
    direction[0] = 1.0
  depth = (key_points - centre) @ direction
  return np.sort(np.argsort(depth, kind="mergesort")[:num_visible])


@numba.njit(cache=True)
def centre_in_hand_frame(points, palm, yaw):
  """Mean of ``points`` (k, 3) relative to ``palm``, turned into the frame of the
  hand's heading ``yaw`` (x along the palm normal, z up)."""
  count = points.shape[0]
  mx, my, mz = 0.0, 0.0, 0.0
  for i in range(count):  # row by row, as NumPy's mean over axis 0
    mx += points[i, 0]
    my += points[i, 1]
    mz += points[i, 2]
  dx, dy, dz = mx / count - palm[0], my / count - palm[1], mz / count - palm[2]
  c, s = math.cos(yaw), math.sin(yaw)
  out = np.empty(3)
  out[0] = c * dx + s * dy
  out[1] = -s * dx + c * dy
  out[2] = dz
  return out


_NO_NOISE = np.zeros((0, 3))  # the noise argument of a noise-free view


def draw_noise(settings, random_state):
  """(noise, noisy): the per-point noise of one view, (k, 3) for the k points
  it holds, drawn from ``random_state`` only where ``settings`` has noise."""
  if settings.noise_std <= 0:
    return _NO_NOISE, False
  visible = settings.num_visible if settings.partial_view else NUM_KEY_POINTS
  return random_state.normal(0.0, settings.noise_std, size=(visible, 3)), True


@numba.njit(cache=True)
def noisy_view(key_points, viewpoint, noise, noisy, partial, num_visible):
  """The observed key points (k, 3) and their indices into the 27: the
  ``num_visible`` facing ``viewpoint`` where ``partial`` (else all), plus
  ``noise`` where ``noisy``."""
  if partial:
    indices = visible_indices(key_points, viewpoint, num_visible)
  else:
    indices = np.arange(key_points.shape[0])
  observed = np.empty((indices.shape[0], 3))
  for i in range(indices.shape[0]):
    for axis in range(3):
      observed[i, axis] = key_points[indices[i], axis]
      if noisy:
        observed[i, axis] += noise[i, axis]
  return observed, indices


def observe_key_points(key_points, viewpoint, settings, random_state):
  """The observed key points (k, 3) and their indices into the 27."""
  noise, noisy = draw_noise(settings, random_state)
  return noisy_view(np.ascontiguousarray(key_points, dtype=float),
                    np.ascontiguousarray(viewpoint, dtype=float), noise, noisy,
                    settings.partial_view, settings.num_visible)
