"""Per-iteration training logs: CSV, TensorBoard, and the learning-curve PNG."""

from __future__ import annotations

import csv
import math
import pathlib

from agents.cli import reports_bad_input
from graspsuite.tasks.rewards import RewardWeights, TERM_NAMES

COLUMNS = (("iteration", "frames", "fps", "collect_seconds", "update_seconds", "episodes",
            "episode_return", "episode_length", "success_rate", "loss_objective", "loss_critic",
            "loss_entropy") + tuple(f"term_{name}" for name in TERM_NAMES)
           + ("physics_errors",))  # episodes ended by unstable physics


class TrainingLog:
  """Appends one row per iteration to ``progress.csv`` (and TensorBoard)."""

  def __init__(self, directory, tensorboard=True, resume_iteration=None):
    """``resume_iteration``: drop rows logged after that checkpointed iteration
    (a killed run may have logged iterations it never checkpointed)."""
    self.directory = pathlib.Path(directory)
    self.directory.mkdir(parents=True, exist_ok=True)
    self.csv_path = self.directory / "progress.csv"
    if resume_iteration is not None and self.csv_path.exists():
      _rewrite_up_to(self.csv_path, COLUMNS, resume_iteration)
    new = not self.csv_path.exists()
    self._file = self.csv_path.open("a", newline="")
    self._writer = csv.DictWriter(self._file, fieldnames=COLUMNS)
    if new:
      self._writer.writeheader()
    self._tensorboard = None
    if tensorboard:
      try:
        from torch.utils.tensorboard import SummaryWriter  # pylint: disable=import-outside-toplevel
        self._tensorboard = SummaryWriter(str(self.directory / "tensorboard"))
      except ImportError:
        self._tensorboard = None

  def write(self, row):
    self._writer.writerow({key: row.get(key, "") for key in COLUMNS})
    self._file.flush()
    if self._tensorboard is not None:
      for key, value in row.items():
        if key not in ("iteration", "frames") and value not in ("", None):
          self._tensorboard.add_scalar(f"train/{key}", float(value), int(row["frames"]))
      self._tensorboard.flush()

  def close(self):
    self._file.close()
    if self._tensorboard is not None:
      self._tensorboard.close()


PART_COLUMNS = ("iteration", "worker", "frames", "batch", "draw", "reset", "before-step half",
                "physics", "measurements", "after-step half", "policy observation")


class PartSecondsLog:
  """``part_seconds.csv``: each collector worker's seconds of each batch by
  part (``logging.part_seconds``: the lean collector's ``part_seconds``), one
  row a worker and iteration; for benchmarks (``benchmarks/whole_run.py``)."""

  def __init__(self, directory, resume_iteration=None):
    self.path = pathlib.Path(directory) / "part_seconds.csv"
    _rewrite_up_to(self.path, PART_COLUMNS, resume_iteration)  # a new run starts it afresh

  def write(self, iteration, frames_per_worker, parts):
    """``parts``: one dict of seconds a worker."""
    with self.path.open("a", newline="") as handle:
      writer = csv.DictWriter(handle, fieldnames=PART_COLUMNS)
      for worker, seconds in enumerate(parts):
        writer.writerow({"iteration": iteration, "worker": worker, "frames": frames_per_worker,
                         **{k: round(float(seconds.get(k, 0.0)), 6) for k in PART_COLUMNS[3:]}})


def _rewrite_up_to(path, columns, iteration):
  """Rewrites the CSV log ``path`` with its header and its rows up to
  ``iteration`` (a resumed run drops what it logged after its checkpoint;
  ``None``: no rows)."""
  kept = [] if iteration is None or not path.exists() else [
      r for r in read_progress(path) if int(r["iteration"]) <= iteration]
  with path.open("w", newline="") as handle:
    writer = csv.DictWriter(handle, fieldnames=columns)
    writer.writeheader()
    writer.writerows(kept)


def read_progress(csv_path):
  with open(csv_path, newline="") as handle:
    return list(csv.DictReader(handle))


def run_weights(run_dir):
  """The reward weights of a run, from its checkpoint's config (paper weights
  without one); for a curriculum, those after its last stage."""
  return run_weight_stages(run_dir)[-1][1]


def run_weight_stages(run_dir):
  """[(end frames, RewardWeights)] of a run's curriculum stages (the last
  ends at infinity), from its checkpoint's config; the paper's weights
  without a checkpoint."""
  checkpoint = pathlib.Path(run_dir) / "checkpoint.pt"
  if not checkpoint.is_file():
    return [(math.inf, RewardWeights())]
  from omegaconf import OmegaConf  # pylint: disable=import-outside-toplevel
  from agents.training.checkpoint import load_checkpoint  # pylint: disable=import-outside-toplevel
  from agents.training.curriculum import stages  # pylint: disable=import-outside-toplevel
  config = OmegaConf.create(load_checkpoint(checkpoint)["config"])
  config.setdefault("env", {}).setdefault("task_kwargs", {})
  return weight_stages(stages(config, total_frames=math.inf))


def weight_stages(run_stages):
  """[(end frames, RewardWeights)] of a run's stages (:func:`agents.training.curriculum.stages`)."""
  from agents.training.curriculum import task_kwargs_of  # pylint: disable=import-outside-toplevel
  return [(stage.end, RewardWeights.from_mapping(task_kwargs_of(stage).get("reward_weights")))
          for stage in run_stages]


def weights_of_rows(rows, weights):
  """The RewardWeights each progress row was collected under: ``weights``
  is one RewardWeights or the stages of :func:`run_weight_stages` (a row
  belongs to the first stage that ends at or after its frame count)."""
  if isinstance(weights, RewardWeights) or weights is None:
    return [weights or RewardWeights()] * len(rows)
  result = []
  for row in rows:
    frames = float(row["frames"])
    result.append(next((w for end, w in weights if frames <= end), weights[-1][1]))
  return result


def plot_learning_curve(csv_path, png_path, weights=None):
  """One line per weighted reward term (mean per-episode sum) and their
  total. ``weights``: a RewardWeights, or a curriculum's stages
  (:func:`run_weight_stages`), each row weighed with its own stage's."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  rows = [r for r in read_progress(csv_path) if r["episodes"] not in ("", "0")]
  row_weights = weights_of_rows(rows, weights)
  frames = [float(r["frames"]) / 1e6 for r in rows]
  figure, (axis, lower) = plt.subplots(2, 1, figsize=(7, 5.6), dpi=120, sharex=True,
                                      gridspec_kw={"height_ratios": (3, 1.3)})
  axis.plot(frames, [float(r["episode_return"]) for r in rows], color="tab:blue", linewidth=2.2,
            label="total (sum of terms)")
  colours = ("tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")
  for name, colour in zip(TERM_NAMES, colours):
    values = [getattr(w, name) for w in row_weights]
    distinct = [f"{v:g}" for k, v in enumerate(values) if k == 0 or v != values[k - 1]]
    axis.plot(frames, [v * float(r[f"term_{name}"]) for v, r in zip(values, rows)],
              color=colour, linewidth=1.2, label=f"{' -> '.join(distinct) or '0'} x {name}")
  if not isinstance(weights, RewardWeights) and weights is not None:
    for end, _ in weights[:-1]:  # where a curriculum stage ended
      for panel in (axis, lower):
        panel.axvline(end / 1e6, color="grey", linestyle=":", linewidth=1)
  axis.set_ylabel("per-episode reward")
  axis.set_title("Learning curve (weighted reward terms)")
  axis.grid(alpha=0.3)
  axis.legend(fontsize=7, loc="upper left")
  lower.plot(frames, [float(r["success_rate"]) for r in rows], color="tab:green", linewidth=1.2)
  lower.set_ylim(0, 1)
  lower.set_ylabel("episodes ending\nin a stable grasp", fontsize=8)
  lower.set_xlabel("environment frames (millions)")
  lower.grid(alpha=0.3)
  figure.tight_layout()
  figure.savefig(png_path)
  plt.close(figure)
  return png_path


@reports_bad_input("python -m agents.training.log")
def main(argv=None):
  """Draws the learning curve of a (possibly still running or killed) run."""
  import argparse  # pylint: disable=import-outside-toplevel
  parser = argparse.ArgumentParser(description=main.__doc__)
  parser.add_argument("run_dir", help="a training output folder holding progress.csv")
  parser.add_argument("--png", default=None, help="default: RUN_DIR/learning_curve.png")
  args = parser.parse_args(argv)
  run = pathlib.Path(args.run_dir)
  print(plot_learning_curve(run / "progress.csv", args.png or run / "learning_curve.png",
                            run_weight_stages(run)))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
