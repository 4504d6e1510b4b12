"""How much a run's snapshots differ, against what its selection read of them.

    python -m agents.experiments.snapshot_spread RUN [--rows dynamic_8n]
        [--props wood_block] [--trials 100] [--seed 2000] [--stages]
        [--average K] [--workers 1] [--output RUN/snapshot_spread]

Selection (agents/training/selection.py) reads each snapshot on about 20
trials a cell, so its readings of one snapshot scatter by some ten points.
This evaluates every snapshot the run kept (``RUN/snapshots/``, written with
``logging.snapshot_every``) on ``--trials`` fresh trials a cell from
``--seed`` (the lift test, as selection runs it), on seeds that neither
select (below 1000) nor report (1000-1099): 2000 on by default. With
``--stages`` also the run's stage ends (``RUN/stages/``); with ``--average
K`` also the policy whose weights are the mean of the last K snapshots'
(:func:`~agents.training.checkpoint.average_checkpoints`, written to the
output folder). It writes ``spread.csv`` (each checkpoint's fresh lift rate
and its 95 % Wilson interval beside selection's reading) and ``spread.png``
(one panel a cell). Run again, it keeps what it has already evaluated
(by label, cells, trials and seed).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import pathlib
import re

from agents.cli import reports_bad_input, stop_on_signals
from agents.evaluation.protocol import UNSEEN_PROPS, evaluate
from agents.training.checkpoint import average_checkpoints, save_checkpoint
from agents.training.selection import REPORTING_SEED, TABLE_NAME
from graspsuite.tasks.scenarios import TABLE_I_ROWS

# Fresh trials start here: above the selection seeds and past the reporting ones.
DEFAULT_SEED = 2000
REPORTING_TRIALS = 100  # seeds 1000-1099 report (README, docs/evaluation.md)
# The level lines' colours (selection's reading is red, the snapshots blue).
_LEVEL_COLOURS = ["tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:gray", "tab:cyan"]
_SNAPSHOT = re.compile(r"iteration_(\d+)\.pt$")


def snapshots(run):
  """{iteration: path} of the snapshots in ``run``/snapshots."""
  folder = pathlib.Path(run) / "snapshots"
  found = {int(m.group(1)): path for path in sorted(folder.glob("iteration_*.pt"))
           if (m := _SNAPSHOT.search(path.name))}
  if not found:
    raise ValueError(f"no snapshots in {folder} (a run keeps one at each selection, and more "
                     f"with logging.snapshot_every)")
  return found


def selection_readings(run):
  """{iteration: {cell: lift}} of ``run``'s selection.csv (empty without one);
  a cell is a row's name or a prop's."""
  path = pathlib.Path(run) / TABLE_NAME
  if not path.exists():
    return {}
  with path.open() as f:
    return {int(line["iteration"]): {key[len("lift_"):]: float(value)
                                     for key, value in line.items()
                                     if key.startswith("lift_") and value != ""}
            for line in csv.DictReader(f)}


def wilson_interval(successes, trials, z=1.96):
  """The 95 % Wilson score interval of a rate of ``successes`` in ``trials``."""
  if trials <= 0:
    raise ValueError(f"need at least one trial, got {trials}")
  p = successes / trials
  centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
  half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
  return max(0.0, centre - half), min(1.0, centre + half)


def check_seeds(seed, trials):
  """Raises a ValueError where the fresh trials would reach the selection or
  the reporting seeds."""
  if seed < REPORTING_SEED + REPORTING_TRIALS:
    raise ValueError(f"seeds {seed}-{seed + trials - 1} overlap the selection (below "
                     f"{REPORTING_SEED}) or "
                     f"the reporting seeds ({REPORTING_SEED}-"
                     f"{REPORTING_SEED + REPORTING_TRIALS - 1}); start at "
                     f"{REPORTING_SEED + REPORTING_TRIALS} or later")


def spread_rows(fresh, readings, trials):
  """The CSV's rows, one a checkpoint and a cell, from ``fresh`` ({label:
  (iteration or None, {cell: lift rate})}, snapshots first) and selection's
  ``readings``."""
  rows = []
  for label, (iteration, rates) in fresh.items():
    for cell, rate in rates.items():
      low, high = wilson_interval(round(rate * trials), trials)
      reading = readings.get(iteration, {}).get(cell) if iteration is not None else None
      rows.append({"checkpoint": label, "iteration": "" if iteration is None else iteration,
                   "cell": cell, "trials": trials, "lift": round(rate, 4), "low": round(low, 4),
                   "high": round(high, 4),
                   "selection_lift": "" if reading is None else round(reading, 4)})
  return rows


def plot_spread(rows, path):
  """One panel a cell: each snapshot's fresh rate with its interval and
  selection's reading of it; the other checkpoints (stage ends, averages) as
  level lines."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  cells = list(dict.fromkeys(row["cell"] for row in rows))
  figure, axes = plt.subplots(1, len(cells), figsize=(4.6 * len(cells), 3.6), squeeze=False)
  for axis, cell in zip(axes[0], cells):
    mine = [row for row in rows if row["cell"] == cell and row["iteration"] != ""]
    if mine:
      errors = [[100 * (row["lift"] - row["low"]) for row in mine],
                [100 * (row["high"] - row["lift"]) for row in mine]]
      axis.errorbar([row["iteration"] for row in mine], [100 * row["lift"] for row in mine],
                    yerr=errors, fmt="o-", capsize=3,
                    label=f"snapshots, {mine[0]['trials']} fresh trials (95 %)")
      read = [(row["iteration"], 100 * row["selection_lift"]) for row in mine
              if row["selection_lift"] != ""]
      if read:
        axis.plot(*zip(*read), "x--", color="tab:red", label="selection's reading")
    others = [row for row in rows if row["cell"] == cell and row["iteration"] == ""]
    for row, colour in zip(others, itertools.cycle(_LEVEL_COLOURS)):
      axis.axhline(100 * row["lift"], color=colour, linestyle=":",
                   label=f"{row['checkpoint']}: {100 * row['lift']:.0f} %")
    axis.set_title(cell)
    axis.set_xlabel("iteration")
    axis.set_ylabel("lift [%]")
    axis.set_ylim(0, 105)
    axis.grid(alpha=0.3)
    axis.legend(loc="lower left", fontsize=7)
  figure.tight_layout()
  figure.savefig(path, dpi=110)
  plt.close(figure)


def checkpoints_to_evaluate(run, stages, average, output):
  """{label: (iteration or None, path)}: the snapshots, then where asked the
  stage ends and the mean of the last ``average`` snapshots (written to
  ``output``)."""
  found = snapshots(run)
  chosen = {f"iteration {iteration}": (iteration, path) for iteration, path in found.items()}
  if stages:
    ends = sorted((pathlib.Path(run) / "stages").glob("*.pt"))
    if not ends:
      raise ValueError(f"no stage ends in {pathlib.Path(run) / 'stages'}")
    chosen.update({f"stage {path.stem}": (None, path) for path in ends})
  if average:
    if not 1 <= average <= len(found):
      raise ValueError(f"--average takes 1 to {len(found)} snapshots (the run has {len(found)}), "
                       f"got {average}")
    last = list(found)[-average:]
    label = f"mean of iterations {last[0]}-{last[-1]}"
    path = save_checkpoint(output / f"average_{last[0]}_{last[-1]}.pt",
                           average_checkpoints([found[i] for i in last]))
    chosen[label] = (None, path)
  return chosen


@reports_bad_input("python -m agents.experiments.snapshot_spread")
def main(argv=None):
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.snapshot_spread",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("run", help="a run folder with snapshots/")
  parser.add_argument("--rows", nargs="*", default=["dynamic_8n"], choices=list(TABLE_I_ROWS))
  parser.add_argument("--props", nargs="*", default=["wood_block"], choices=list(UNSEEN_PROPS))
  parser.add_argument("--trials", type=int, default=100)
  parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
  parser.add_argument("--stages", action="store_true", help="also the run's stage ends")
  parser.add_argument("--average", type=int, default=0,
                      help="also the mean of the last K snapshots' weights (0: not)")
  parser.add_argument("--workers", type=int, default=1)
  parser.add_argument("--output", default=None, help="default: RUN/snapshot_spread")
  parser.add_argument("--no-progress", action="store_true")
  args = parser.parse_args(argv)
  if args.trials < 1:
    parser.error("--trials must be positive")
  if not args.rows and not args.props:
    parser.error("name at least one row or prop")
  check_seeds(args.seed, args.trials)
  output = pathlib.Path(args.output or pathlib.Path(args.run) / "snapshot_spread")
  output.mkdir(parents=True, exist_ok=True)
  chosen = checkpoints_to_evaluate(args.run, args.stages, args.average, output)
  cells = list(args.rows) + list(args.props)
  fresh = {}
  with stop_on_signals():
    for label, (iteration, path) in chosen.items():
      name = label.replace(" ", "_")
      done = output / f"{name}.json"
      summary = json.loads(done.read_text()) if done.exists() else None
      if summary is None or summary.get("cells") != cells or summary.get("trials") != args.trials \
          or summary.get("seed") != args.seed:
        result = evaluate(policy="trained", checkpoint=str(path), trials=args.trials,
                          seed=args.seed, workers=args.workers, rows=tuple(args.rows),
                          props=tuple(args.props), task_kwargs={"test": "lift"},
                          output=output / name, plot=False, progress=not args.no_progress)
        parts = dict(result["rows"], **result["props"])
        summary = {"checkpoint": path.name, "cells": cells, "trials": args.trials,
                   "seed": args.seed, "lift": {cell: parts[cell]["lift"] for cell in cells}}
        done.write_text(json.dumps(summary) + "\n")
      fresh[label] = (iteration, summary["lift"])
      print(f"{label}: " + ", ".join(f"{cell} {100 * rate:.0f} %"
                                     for cell, rate in summary["lift"].items()), flush=True)
  rows = spread_rows(fresh, selection_readings(args.run), args.trials)
  with (output / "spread.csv").open("w", newline="") as f:
    writer = csv.DictWriter(f, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
  plot_spread(rows, output / "spread.png")
  print(f"wrote {output / 'spread.csv'} and {output / 'spread.png'}")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
