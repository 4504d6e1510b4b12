"""Every recipe run against the bar: how often a seed meets it, by variant and by cell.

    python -m agents.experiments.bar_tally [--runs runs] [--output docs/recipe_tally]
        [--push-classes docs/push_reach/push_reach.csv]

Reads every ``RUNS/recipe_sS`` and ``RUNS/recipe_NAME_sS`` folder (the
layout of agents.experiments.recipe) whose best.pt has its reporting
evaluation (``evaluation/``, and the YCB meshes' ``evaluation_ycb/`` where
written) and holds each to the recipe's bar (:func:`agents.experiments.recipe.bar`).
It writes, in ``--output``:

* ``tally.md``: per variant its seeds and how many of them meet each
  criterion and the whole bar; per lift cell (the Table I rows, the
  stand-ins, the meshes) in how many runs it falls below the bar, with the
  median and the range of its lift;
* ``tally.csv``: one row a run, its verdict on each criterion, what falls
  short, and how many of the snapshots its selection read (selection.csv)
  read the bar on the selection seeds;
* ``tally.png``: each cell's share of runs below the bar.

With ``--push-classes`` (the ``push_reach.csv`` of ``python -m
agents.experiments.push_reach`` on the dynamic 8 N row and the reporting
seeds; by default the committed one where present) tally.md also splits each run's
8 N trials by where the push alone leaves the cube (left the workspace,
out of reach, in reach) and gives the lifted trials of each class for the
runs at the bar and for those below it: whether a run falls short by
losing cubes that stop within reach or by not catching those that do not.

A variant's seeds are draws of one recipe; the cells' shares say which
cells a next variant has to move, and by how much a single seed's pass or
miss can be trusted.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import re
import statistics

from agents.cli import reports_bad_input
from agents.experiments.push_reach import CLASSES as PUSH_CLASSES
from agents.experiments.recipe import BAR_CRITERIA, bar, below_bar, cells, lift_bar, wall_seconds
from agents.training.selection import TABLE_NAME

PUSH_ROW = "dynamic_8n"  # the row push_reach.csv classifies (push_reach's default)
DEFAULT_PUSH_CLASSES = pathlib.Path("docs/push_reach/push_reach.csv")
RUN_NAME = re.compile(r"^recipe(?:_(?P<variant>.+))?_s(?P<seed>\d+)$")
DEFAULT_VARIANT = "recipe"  # runs/recipe_s<seed>: the default config


def evaluated_runs(root):
  """[(variant, seed, folder)] of every recipe run under ``root`` with a
  reporting evaluation, the default recipe's first, then by variant and seed."""
  found = []
  for folder in pathlib.Path(root).iterdir():
    match = RUN_NAME.match(folder.name)
    if match and (folder / "evaluation" / "evaluation.json").exists():
      found.append((match["variant"] or DEFAULT_VARIANT, int(match["seed"]), folder))
  return sorted(found, key=lambda run: (run[0] != DEFAULT_VARIANT, run[0], run[1]))


def selection_at_bar(folder):
  """(snapshots the run's selection read, how many of them read every cell at
  or above the bar on the selection seeds), from its selection.csv; (0, 0)
  without one. Selection sees the stand-ins, not the YCB meshes."""
  path = pathlib.Path(folder) / TABLE_NAME
  if not path.exists():
    return 0, 0
  with path.open(newline="") as handle:
    snapshots = list(csv.DictReader(handle))
  at_bar = sum(not any(below_bar(column[len("lift_"):], float(value))
                       for column, value in snapshot.items()
                       if column.startswith("lift_") and value)
               for snapshot in snapshots)
  return len(snapshots), at_bar


def tally(runs):
  """Each run held to the bar: [{variant, seed, folder, criteria, whole, lifts,
  short, selection}] where ``criteria`` is :func:`bar`'s verdicts, ``whole``
  whether it meets every criterion (False where one is unknown: a wall time
  not recorded), ``short`` the lift cells below the bar and ``selection``
  :func:`selection_at_bar`'s pair."""
  result = []
  for variant, seed, folder in runs:
    run_cells = cells(folder)
    criteria, _ = bar(run_cells, wall_seconds(folder))
    lifts = {part: value for (part, column), value in run_cells.items() if column == "lift"}
    short = [part for part, value in lifts.items() if below_bar(part, value)]
    result.append({"variant": variant, "seed": seed, "folder": folder, "criteria": criteria,
                   "whole": all(met is True for met, _ in criteria.values()), "lifts": lifts,
                   "short": short, "selection": selection_at_bar(folder)})
  return result


def by_variant(records):
  """{variant: {"seeds": [...], "whole": n, criterion: n met}} in the records' order."""
  table = {}
  for record in records:
    entry = table.setdefault(record["variant"], {"seeds": [], "whole": 0,
                                                 **{c: 0 for c in BAR_CRITERIA}})
    entry["seeds"].append(record["seed"])
    entry["whole"] += record["whole"]
    for criterion, (met, _) in record["criteria"].items():
      entry[criterion] += met is True
  return table


def by_cell(records):
  """[(part, runs with the cell, runs below the bar, median lift, least, most)]
  in the order the cells first appear."""
  parts = []
  for record in records:
    parts += [part for part in record["lifts"] if part not in parts]
  rows = []
  for part in parts:
    values = [r["lifts"][part] for r in records if part in r["lifts"]]
    short = sum(part in r["short"] for r in records)
    rows.append((part, len(values), short, statistics.median(values), min(values), max(values)))
  return rows


def independent_share(cell_rows):
  """The share of runs that would clear every lift cell if the cells fell
  short independently, each as often as it did: the product of their shares
  at or above the bar."""
  share = 1.0
  for _, n, short, *_ in cell_rows:
    share *= 1 - short / n
  return share


def read_push_classes(path):
  """{trial seed: class} of a push_reach.csv."""
  with pathlib.Path(path).open(newline="") as handle:
    return {int(row["seed"]): row["class"] for row in csv.DictReader(handle)}


def push_split(records, classes):
  """Each run's trials of the 8 N row by push class: [(run at the row's bar,
  {class: lifted trials})] for the runs whose every trial of the row has a
  class (the same trial seeds as push_reach's), and {class: trials}."""
  split = []
  for record in records:
    path = pathlib.Path(record["folder"]) / "evaluation" / "evaluation.json"
    trials = [t for t in json.loads(path.read_text()).get("trials", [])
              if t["row"] == PUSH_ROW and t.get("prop") is None]
    if not trials or any(t["seed"] not in classes for t in trials):
      continue
    lifted = {name: 0 for name in PUSH_CLASSES}
    for trial in trials:
      lifted[classes[trial["seed"]]] += bool(trial["lift"])
    split.append((PUSH_ROW not in record["short"], lifted))
  sizes = {name: sum(c == name for c in classes.values()) for name in PUSH_CLASSES}
  return split, sizes


def _push_lines(split, sizes):
  lines = ["", f"The {PUSH_ROW} trials by where the push alone leaves the cube "
           "(`push_reach.csv`, the passive hand at home), lifted of each class: the "
           "median (and range) over the runs at the row's bar and over those below it:", "",
           "| class | trials | runs at the bar | runs below the bar |", "|---|---|---|---|"]
  groups = [[lifted for at, lifted in split if at], [lifted for at, lifted in split if not at]]
  for name in PUSH_CLASSES:
    shown = []
    for group in groups:
      values = [lifted[name] for lifted in group]
      shown.append(f"{statistics.median(values):g} ({min(values)}–{max(values)})"
                   if values else "–")
    lines.append(f"| {name.replace('_', ' ')} | {sizes[name]} | " + " | ".join(shown) + " |")
  lines += ["", f"{len(groups[0])} runs at the bar, {len(groups[1])} below it."]
  return lines


def _percent(value):
  return f"{100 * value:.0f} %"


def markdown(records, push=None):
  """tally.md's text; ``push`` :func:`push_split`'s pair, or None."""
  variants = by_variant(records)
  whole = sum(r["whole"] for r in records)
  lines = [f"{len(records)} recipe runs with a reporting evaluation, {whole} of them meeting the "
           "whole bar (docs/training.md, \"Across seeds\"; `python -m "
           "agents.experiments.bar_tally`).", "",
           "| variant | seeds | whole bar | " + " | ".join(BAR_CRITERIA) + " |",
           "|---|---|---|" + "---|" * len(BAR_CRITERIA)]
  for variant, entry in variants.items():
    n = len(entry["seeds"])
    lines.append(f"| {variant} | {' '.join(map(str, entry['seeds']))} | {entry['whole']} of {n} | "
                 + " | ".join(f"{entry[c]} of {n}" for c in BAR_CRITERIA) + " |")
  lines += ["", "Each lift cell over the runs that have it: how many fall below the bar "
            "(a Table I row at the paper's lift less 5 points, an object at 85 %), and its "
            "lift:", "",
            "| cell | bar | runs below the bar | median lift | range |", "|---|---|---|---|---|"]
  cell_rows = by_cell(records)
  for part, n, short, median, least, most in cell_rows:
    lines.append(f"| {part} | {lift_bar(part)} % | {short} of {n} | {_percent(median)} | "
                 f"{_percent(least)}–{_percent(most)} |")
  clear = sum(not r["short"] for r in records)
  lines += ["", f"{clear} of {len(records)} runs clear every lift cell; were the cells to fall "
            f"short independently, each as often as above, {_percent(independent_share(cell_rows))}"
            " would."]
  selected = [r["selection"] for r in records if r["selection"][0]]
  if selected:
    snapshots = sum(n for n, _ in selected)
    at_bar = sum(k for _, k in selected)
    lines += ["", f"Selection read {snapshots} snapshots of {len(selected)} runs on its seeds: "
              f"{at_bar} of them, in {sum(k > 0 for _, k in selected)} runs, at or above the bar "
              "on every row and stand-in (20 trials a cell; the YCB meshes unseen there)."]
  if push and push[0]:
    lines += _push_lines(*push)
  return "\n".join(lines) + "\n"


def write_outputs(records, output, push_classes=None):
  """tally.md, tally.csv and tally.png in ``output``; ``push_classes`` a
  push_reach.csv for the 8 N split, or None."""
  output = pathlib.Path(output)
  output.mkdir(parents=True, exist_ok=True)
  push = push_split(records, read_push_classes(push_classes)) if push_classes else None
  (output / "tally.md").write_text(markdown(records, push))
  with (output / "tally.csv").open("w", newline="") as handle:
    writer = csv.writer(handle)
    writer.writerow(["variant", "seed", "run", "whole_bar", *BAR_CRITERIA, "short",
                     "selected_snapshots", "snapshots_at_bar"])
    for r in records:
      verdicts = ["" if met is None else int(met) for met, _ in r["criteria"].values()]
      writer.writerow([r["variant"], r["seed"], r["folder"].name, int(r["whole"]), *verdicts,
                       " ".join(r["short"]), *r["selection"]])
  _plot(by_cell(records), len(records), output / "tally.png")
  return output


def _plot(cell_rows, runs, path):
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  figure, axis = plt.subplots(figsize=(7, 0.28 * len(cell_rows) + 1.2))
  names = [part for part, *_ in cell_rows]
  shares = [100 * short / n for _, n, short, *_ in cell_rows]
  axis.barh(range(len(names)), shares, color="tab:red")
  axis.set_yticks(range(len(names)), names, fontsize=8)
  axis.invert_yaxis()
  axis.set_xlim(0, 100)
  axis.set_xlabel("runs below the bar [%]")
  axis.set_title(f"Each cell below the bar, over {runs} recipe runs", fontsize=10)
  axis.grid(axis="x", alpha=0.3)
  figure.tight_layout()
  figure.savefig(path, dpi=110)
  plt.close(figure)


def parse_args(argv=None):
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.bar_tally",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("--runs", default="runs", help="the folder holding recipe*_s<seed>/")
  parser.add_argument("--output", default="docs/recipe_tally")
  parser.add_argument("--push-classes", default=None,
                      help="push_reach.csv of the 8 N row on the reporting seeds (default "
                      f"{DEFAULT_PUSH_CLASSES}, skipped where missing)")
  return parser.parse_args(argv)


@reports_bad_input("python -m agents.experiments.bar_tally")
def main(argv=None):
  args = parse_args(argv)
  if not pathlib.Path(args.runs).is_dir():
    raise ValueError(f"--runs {args.runs} is not a folder")
  records = tally(evaluated_runs(args.runs))
  if not records:
    raise ValueError(f"no recipe run under {args.runs} has a reporting evaluation "
                     "(recipe*_s<seed>/evaluation/evaluation.json)")
  if args.push_classes is None:
    push_classes = DEFAULT_PUSH_CLASSES if DEFAULT_PUSH_CLASSES.exists() else None
  elif pathlib.Path(args.push_classes).is_file():
    push_classes = pathlib.Path(args.push_classes)
  else:
    raise ValueError(f"--push-classes {args.push_classes} is not a file")
  output = write_outputs(records, args.output, push_classes)
  print((output / "tally.md").read_text())
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
