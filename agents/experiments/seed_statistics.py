"""A cell's spread over seeds: mean, interquartile mean, bootstrap interval.

With a handful of seeds per cell, the interquartile mean (the mean of the
middle half, trimmed 25 % at each end, interpolating at the edges as
Agarwal et al. 2021 do) is less swayed by one outlying seed than the mean,
and a percentile bootstrap over the seeds says how far either could move.
Each cell is one task, so the stratified bootstrap of that paper (resampling
runs within each task) is, per cell, the plain bootstrap over its seeds;
this module computes it with numpy (``rliable`` is not a dependency).
"""

from __future__ import annotations

import numpy as np

BOOTSTRAP_SAMPLES = 10_000
CONFIDENCE = 0.95


def interquartile_mean(values):
  """The mean of the middle 50 % of ``values`` (a fraction of the edge values
  weighs in where 25 % of their count is not whole)."""
  x = np.sort(np.asarray(values, dtype=float))
  n = x.size
  if n == 0:
    raise ValueError("no values")
  low, high = 0.25 * n, 0.75 * n
  weights = np.clip(np.minimum(np.arange(1, n + 1), high) - np.maximum(np.arange(n), low), 0, 1)
  return float((weights * x).sum() / weights.sum())


def bootstrap_interval(values, statistic=interquartile_mean, samples=BOOTSTRAP_SAMPLES,
                       confidence=CONFIDENCE, seed=0):
  """The percentile bootstrap interval (low, high) of ``statistic`` over
  ``values``, resampled with replacement ``samples`` times."""
  x = np.asarray(values, dtype=float)
  rng = np.random.default_rng(seed)
  draws = rng.integers(0, x.size, size=(samples, x.size))
  stats = np.array([statistic(x[row]) for row in draws])
  tail = (1.0 - confidence) / 2
  return float(np.quantile(stats, tail)), float(np.quantile(stats, 1.0 - tail))


def describe(values):
  """{mean, iqm, low, high} of one cell's values over seeds (the interval is the IQM's)."""
  low, high = bootstrap_interval(values)
  return {"mean": float(np.mean(values)), "iqm": interquartile_mean(values), "low": low,
          "high": high}
