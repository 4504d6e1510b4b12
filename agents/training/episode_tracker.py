"""The episodes that end in a training batch: their returns, lengths and reward terms.

A batch is ``[..., time]`` (workers, worlds, steps), and an episode may span
batches of one collector, so :class:`EpisodeTracker` keeps each world's
running sums from batch to batch. The sums run in float32, step after step,
in one compiled call a batch: 0.03-0.07 ms (``benchmarks/ppo_update.py``)
where a loop of torch operations over the batch's steps took 3-7 ms of
every iteration's update (docs/performance.md). Its rows, and so the logs,
are those the torch loop gave, bit for bit (``tests/test_episode_tracker.py``).
"""

from __future__ import annotations

import numba
import numpy as np
import torch

from graspsuite.tasks.rewards import TERM_NAMES

# One row per finished episode: return, length, the reward terms' sums, then
# physics error and stable grasp (the batch's 0 or 1) at its last step.
COLUMNS = ("return", "length") + tuple(TERM_NAMES) + ("physics_error", "stable_grasp")


@numba.njit(cache=True, nogil=True)
def _advance(sums, reward, terms, done, physics, stable, out):
  """Adds each world's steps to its sums in order, writing a row to ``out``
  for each episode that ends (step after step, world after world) and
  zeroing its sums; returns the number of rows written."""
  worlds, steps = reward.shape
  n = 0
  for t in range(steps):
    for e in range(worlds):
      sums[e, 0] += reward[e, t]
      sums[e, 1] += np.float32(1.0)
      for k in range(terms.shape[2]):
        sums[e, 2 + k] += terms[e, t, k]
      if done[e, t]:
        out[n, :sums.shape[1]] = sums[e]
        out[n, -2] = physics[e, t]
        out[n, -1] = stable[e, t]
        sums[e] = 0.0
        n += 1
  return n


class EpisodeTracker:
  """Running per-environment sums of reward and reward terms across the
  batches of one collector (a new collector resets its worlds: a new tracker)."""

  def __init__(self):
    self._sums = None

  def update(self, data):
    """Statistics of the episodes that ended in ``data`` ([..., time]): one row
    per episode of :data:`COLUMNS`, in the order they ended (world by world
    within a step); None when none ended."""
    nxt = data["next"]
    steps = nxt["reward"].shape[-2]  # [..., time, 1]: flatten workers and batched envs
    reward, terms, done, stable, physics = (
        np.ascontiguousarray(nxt[key].reshape(-1, steps, nxt[key].shape[-1]).numpy())
        for key in ("reward", "reward_terms", "done", "stable_grasp", "physics_error"))
    worlds = reward.shape[0]
    if self._sums is None or self._sums.shape[0] != worlds:
      self._sums = np.zeros((worlds, 2 + len(TERM_NAMES)), dtype=np.float32)
    out = np.empty((worlds * steps, len(COLUMNS)), dtype=np.float32)
    n = _advance(self._sums, reward[..., 0], terms, done[..., 0].astype(np.bool_),
                 physics[..., 0], stable[..., 0], out)
    return torch.from_numpy(out[:n].copy()) if n else None
