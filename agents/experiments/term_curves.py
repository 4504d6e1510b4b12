"""The ablation's learning-curve figure: each reward term against frames, one
panel a term, one line a variant (the paper's figure of Table II's runs).

A run's ``progress.csv`` holds every term's mean per-episode sum, unweighted
(``term_<name>``), so a variant that removed a term (its weight 0) still
shows what the term measures: how often the fingers touched the object
without ``r_contact``, say. Each line is the mean over a variant's seeds,
iteration by iteration, smoothed with a running mean of ``window``
iterations; its band spans the seeds' smoothed curves. The default window
is the collector's restart period (``collector.restart_every``, 100): after
each restart the first episodes to end are the short ones, and the
per-episode sums dip with that period.
"""

from __future__ import annotations

import pathlib

import numpy as np

from agents.training.log import read_progress
from graspsuite.tasks.rewards import TERM_NAMES

TITLES = {"dist_tips": "r_distTips", "vector": "r_vector", "contact": "r_contact",
          "topology": "r_topology", "collision": "p_collision", "obj_vel": "p_objVel"}


def term_curves(run, window=100):
  """(frames, {term: smoothed per-episode sum}) of one run's progress.csv;
  iterations without a finished episode carry the last value forward."""
  rows = read_progress(pathlib.Path(run) / "progress.csv")
  if not rows:
    raise ValueError(f"{run}: progress.csv has no iterations")
  frames = np.array([float(r["frames"]) for r in rows])
  curves = {}
  for name in TERM_NAMES:
    values, last = [], np.nan
    for row in rows:
      if row["episodes"] not in ("", "0") and row[f"term_{name}"] != "":
        last = float(row[f"term_{name}"])
      values.append(last)
    curves[name] = _running_mean(np.array(values), window)
  return frames, curves


def _running_mean(values, window):
  """The mean of each value and the ``window - 1`` before it (fewer at the
  start), NaNs (before the first episode) left out."""
  finite = np.isfinite(values)
  sums = np.cumsum(np.where(finite, values, 0.0))
  counts = np.cumsum(finite)
  lagged = lambda a: np.concatenate([np.zeros(window), a[:-window]])[:len(a)]  # noqa: E731
  with np.errstate(invalid="ignore", divide="ignore"):
    return (sums - lagged(sums)) / (counts - lagged(counts))


def variant_curves(runs, window=100):
  """(frames, {term: (mean, low, high)}) over the runs of one variant, cut to
  the shortest run."""
  loaded = [term_curves(run, window) for run in runs]
  length = min(len(frames) for frames, _ in loaded)
  frames = loaded[0][0][:length]
  result = {}
  for name in TERM_NAMES:
    stack = np.array([curves[name][:length] for _, curves in loaded])
    result[name] = (np.nanmean(stack, axis=0), np.nanmin(stack, axis=0), np.nanmax(stack, axis=0))
  return frames, result


def plot_term_curves(runs_by_variant, png_path, window=100):
  """The figure: ``runs_by_variant`` {variant: [run folders]}, the control
  first (drawn black and thicker). Returns ``png_path``."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  if not runs_by_variant:
    raise ValueError("no runs to plot")
  figure, axes = plt.subplots(2, 3, figsize=(12, 6.4), dpi=110, sharex=True)
  colours = plt.get_cmap("tab10")
  for k, (variant, runs) in enumerate(runs_by_variant.items()):
    frames, curves = variant_curves(runs, window)
    control = k == 0
    colour = "black" if control else colours(k - 1)
    for axis, name in zip(axes.flat, TERM_NAMES):
      mean, low, high = curves[name]
      axis.plot(frames / 1e6, mean, color=colour, linewidth=2.0 if control else 1.1,
                label=f"{variant} ({len(runs)} seed{'s' if len(runs) > 1 else ''})")
      if len(runs) > 1:
        axis.fill_between(frames / 1e6, low, high, color=colour, alpha=0.12, linewidth=0)
  for axis, name in zip(axes.flat, TERM_NAMES):
    axis.set_title(f"{TITLES.get(name, name)} (unweighted)", fontsize=10)
    axis.grid(alpha=0.3)
  for axis in axes[-1]:
    axis.set_xlabel("environment frames (millions)")
  for axis in axes[:, 0]:
    axis.set_ylabel("per-episode sum")
  axes.flat[0].legend(fontsize=7, loc="upper left")
  figure.suptitle(f"Reward terms during training, each ablation against the full recipe "
                  f"(running mean of {window} iterations; band: the seeds' range)", fontsize=10)
  figure.tight_layout()
  figure.savefig(png_path)
  plt.close(figure)
  return pathlib.Path(png_path)
