"""Choosing a run's best snapshot inside the run, on seeds kept for choosing.

With ``selection.every: N`` a stage evaluates the policy every N
iterations with the evaluation protocol (:func:`agents.evaluation.protocol.evaluate`:
``selection.rows``, ``selection.trials`` a row from ``selection.seed``,
the unseen props with ``selection.props``, each trial with
``selection.test``: ``lift``, half the simulated time of the full
``lift_and_shake``), writes one row per
evaluation to ``selection.csv`` beside progress.csv, and keeps the best
snapshot so far as ``best.pt``. The criterion (``selection.criterion``):

* ``mean_lift``: the mean lift rate over the rows (and the props), ties
  broken by the shorter mean recovery time over the re-grasp rows (a row
  with no recovery counts as 10 s), then by the earlier iteration;
* ``bar``: the least shortfall below the bar of docs/training.md ("Across
  seeds"): the points by which each Table I row's lift falls below the
  paper's less 5, and each prop's below 85 %, summed; ties broken by the
  mean lift, then as ``mean_lift``'s. It weighs the weak rows (dynamic 8 N)
  that a mean over ten parts hides.

Selection seeds lie below :data:`REPORTING_SEED`: the seeds from 1000 on
report a policy (README, docs/evaluation.md) and never choose one. The
time spent evaluating counts in the run's wall time (``seconds`` column).
"""

from __future__ import annotations

import csv
import math
import pathlib
import shutil

from agents.evaluation.protocol import PAPER_TABLE_I, REGRASP_ROWS
from graspsuite.tasks.scenarios import TABLE_I_ROWS, TESTS

REPORTING_SEED = 1000  # seeds from here on report, never select
CRITERIA = ("mean_lift", "bar")
BAR_LIFT_MARGIN = 0.05  # the bar: every Table I lift within 5 points of the paper's
BAR_OBJECT_LIFT = 0.85  # and every unseen object's static lift at 85 %
NO_RECOVERY_SECONDS = 10.0  # a re-grasp row with no recovered trial, for the tie-break
BEST_NAME = "best.pt"
TABLE_NAME = "selection.csv"


def check_selection(selection):
  """Raises a ValueError for selection settings that cannot run, or that would
  use a reporting seed."""
  every, trials, seed = int(selection.every), int(selection.trials), int(selection.seed)
  if every < 0:
    raise ValueError(f"selection.every must be 0 (none) or more, got {every}")
  if every == 0:
    return
  if trials < 1:
    raise ValueError(f"selection.trials must be at least 1, got {trials}")
  if seed < 0 or seed + trials > REPORTING_SEED:
    raise ValueError(f"selection seeds {seed}-{seed + trials - 1} must lie in "
                     f"0-{REPORTING_SEED - 1}: seeds from {REPORTING_SEED} on are the reporting "
                     f"seeds")
  rows = list(selection.rows)
  unknown = sorted(set(rows) - set(TABLE_I_ROWS))
  if not rows or unknown:
    raise ValueError(f"selection.rows must name rows of {', '.join(TABLE_I_ROWS)}, got {rows}")
  if selection.get("test", "lift") not in TESTS or selection.get("test") == "none":
    raise ValueError(f"selection.test must be one of {', '.join(t for t in TESTS if t != 'none')}, "
                     f"got {selection.get('test')!r}")
  if selection.criterion not in CRITERIA:
    raise ValueError(f"unknown selection.criterion {selection.criterion!r}; valid: "
                     f"{', '.join(CRITERIA)}")


def score(summary):
  """(mean lift, mean recovery seconds) of an evaluation summary: the lift over
  its rows and props, the recovery over its re-grasp rows."""
  parts = list(summary["rows"].values()) + list(summary.get("props", {}).values())
  lift = sum(part["lift"] for part in parts) / len(parts)
  times = [summary["rows"][row]["recovery_time"] for row in REGRASP_ROWS if row in summary["rows"]]
  times = [NO_RECOVERY_SECONDS if t is None else t for t in times]
  return lift, (sum(times) / len(times) if times else math.nan)


def shortfall(lifts):
  """The summed shortfall below the bar of ``lifts`` ({row or prop: lift
  rate}): a Table I row below the paper's lift less
  :data:`BAR_LIFT_MARGIN`, any other part (a prop) below
  :data:`BAR_OBJECT_LIFT`; 0 where every part meets it."""
  total = 0.0
  for part, lift in lifts.items():
    floor = (PAPER_TABLE_I[part][0] / 100 - BAR_LIFT_MARGIN if part in PAPER_TABLE_I
             else BAR_OBJECT_LIFT)
    total += max(0.0, floor - lift)
  return total


def summary_lifts(summary):
  """{row or prop: lift rate} of an evaluation summary."""
  return {name: part["lift"] for group in ("rows", "props")
          for name, part in summary.get(group, {}).items()}


def criterion_key(criterion, lifts, recovery, mean=None):
  """What ``criterion`` compares, most weighty first, larger better but for
  the last, the recovery (shorter better): ``mean_lift`` (mean lift,
  recovery), ``bar`` (minus the shortfall, mean lift, recovery). ``mean``:
  the mean lift where it is known already (the table's), else that of
  ``lifts``."""
  if mean is None:
    mean = sum(lifts.values()) / len(lifts)
  if criterion == "mean_lift":
    return mean, recovery
  if criterion == "bar":
    return -shortfall(lifts), mean, recovery
  raise ValueError(f"unknown selection.criterion {criterion!r}; valid: {', '.join(CRITERIA)}")


# Scores within this of each other tie. selection.csv keeps 4 decimals (the
# incumbent comes back from it rounded by up to 5e-5), and two lift rates
# differ by at least 1 / (trials x rows and props), 1e-3 or more here.
TIE = 1e-4


def better(candidate, incumbent):
  """Whether ``candidate`` beats ``incumbent`` (None: any candidate does),
  both keys as :func:`criterion_key` gives, for example (lift, recovery):
  more of the first, or as much and more of the next, ..., or all as much and
  a shorter recovery, the last (within :data:`TIE`, a tie keeps the
  incumbent)."""
  if incumbent is None:
    return True
  *values, recovery = candidate
  *best_values, best_recovery = incumbent
  for value, best_value in zip(values, best_values):
    if abs(value - best_value) > TIE:
      return value > best_value
  if math.isnan(recovery) or math.isnan(best_recovery):
    return False
  return recovery < best_recovery - TIE


class Selection:
  """A run's selection table and best snapshot in ``out``; reads what an
  earlier stretch of the run wrote (a resumed run goes on choosing)."""

  def __init__(self, out):
    self.out = pathlib.Path(out)
    self.table = self.out / TABLE_NAME
    self.best_path = self.out / BEST_NAME
    self.rows = []
    if self.table.exists():
      with self.table.open(newline="") as handle:
        self.rows = list(csv.DictReader(handle))

  def _best_row(self):
    """The table row of the best snapshot so far, or None."""
    chosen = [row for row in self.rows if row["best"] == "1"]
    return chosen[-1] if chosen else None

  @property
  def best(self):
    """(lift, recovery, iteration) of the best snapshot so far, or None."""
    row = self._best_row()
    if row is None:
      return None
    return float(row["mean_lift"]), float(row["mean_recovery"]), int(row["iteration"])

  def _best_key(self, criterion):
    """:func:`criterion_key` of the best snapshot so far, read back from its
    table row (the lifts and their mean as the table keeps them), or None."""
    row = self._best_row()
    if row is None:
      return None
    lifts = {key[len("lift_"):]: float(value) for key, value in row.items()
             if key.startswith("lift_") and value != ""}
    return criterion_key(criterion, lifts, float(row["mean_recovery"]),
                         mean=float(row["mean_lift"]))

  def forget_after(self, iteration):
    """Drops the rows of iterations after ``iteration`` (a resumed run redoes them)."""
    self.rows = [row for row in self.rows if int(row["iteration"]) <= iteration]
    self._write()

  def record(self, summary, snapshot, iteration, frames, stage, seconds, criterion="mean_lift"):
    """Adds an evaluation of ``snapshot`` (taken at ``iteration``); copies it to
    best.pt when it beats the best so far by ``criterion`` (:data:`CRITERIA`).
    Returns the table's new row."""
    lift, recovery = score(summary)
    lifts = summary_lifts(summary)
    wins = better(criterion_key(criterion, lifts, recovery, mean=lift),
                  self._best_key(criterion))
    row = {"iteration": iteration, "frames": frames, "stage": stage,
           **{f"lift_{name}": f"{value:.4f}" for name, value in lifts.items()},
           "mean_lift": f"{lift:.4f}", "mean_recovery": f"{recovery:.4f}",
           "shortfall": f"{shortfall(lifts):.4f}",
           "seconds": f"{seconds:.1f}", "best": "1" if wins else "0"}
    if wins:
      partial = self.best_path.with_name(BEST_NAME + ".partial")
      shutil.copyfile(snapshot, partial)
      partial.replace(self.best_path)  # atomic: a killed run keeps the previous best.pt
    self.rows.append({key: str(value) for key, value in row.items()})
    self._write()
    return row

  def _write(self):
    if not self.rows:
      self.table.unlink(missing_ok=True)
      return
    fields = list(self.rows[0])
    for row in self.rows[1:]:
      fields += [key for key in row if key not in fields]
    partial = self.table.with_name(TABLE_NAME + ".partial")
    with partial.open("w", newline="") as handle:
      writer = csv.DictWriter(handle, fieldnames=fields, restval="")
      writer.writeheader()
      writer.writerows(self.rows)
    partial.replace(self.table)


def evaluate_snapshot(snapshot, selection, output):
  """The evaluation summary of ``snapshot`` under the selection settings."""
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  check_selection(selection)
  return evaluate(policy="trained", checkpoint=str(snapshot), trials=int(selection.trials),
                  seed=int(selection.seed), workers=int(selection.workers),
                  rows=tuple(selection.rows), props=bool(selection.props),
                  task_kwargs={"test": str(selection.get("test", "lift"))}, output=output,
                  plot=False, progress=False)
