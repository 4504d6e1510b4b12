"""The recipe on several seeds: each trained from scratch, its best snapshot
evaluated with the reporting protocol, and every cell's spread over seeds.

    python -m agents.experiments.recipe [--seeds 0 1 2 3] [--config C] [--root runs]
        [--trials 100] [--ycb-root PATH] [--output docs/recipe] [--name NAME]
        [--branch-from ROOT] [--last-stage-draw K] [key=value ...]

Seed ``S`` trains in ``ROOT/recipe_sS`` as ``python -m agents.train seed=S
logging.output_dir=ROOT/recipe_sS key=value ...`` would: the whole recipe of
the config, its selection included (best.pt, selection.csv). Its best.pt is
then evaluated as the README reports a policy: ``--trials`` trials a row on
seeds 1000 on, the six rows of Table I and the unseen stand-ins
(``evaluation/``), and with ``--ycb-root`` the YCB meshes
(``evaluation_ycb/``). ``config.yaml`` in the run is its whole config and
``recipe.json`` records its wall times.

``--name NAME`` puts a variant's seeds in ``ROOT/recipe_NAME_sS``. With
``--branch-from ROOT`` (a root of ``recipe_sS`` folders, or a pattern such
as ``runs/recipe_NAME_s{seed}``) a variant that changes only the later
stages starts each new seed from its base run's state at the end of the
last stage the two configs share (agents.training.branching): the same
iterations as from scratch, without training the shared stages again.

``--last-stage-draw K`` (with a ``--name`` of its own) trains the last stage
again from the same start with its collectors seeded otherwise: another draw
of its episodes and sampling noise, to size how much of a seed's result the
last stage's draw alone moves.

Run again, it goes on where it stopped: a seed that finished training is
not trained again, a shorter one resumes inside its stage, an evaluation
already written is kept. Then it writes ``--output``/seeds.md and seeds.csv
(every seed's cells, and per cell the mean, the interquartile mean and its
95 % bootstrap interval over seeds: agents.experiments.seed_statistics; each
seed against the bar, :func:`bar`) and seeds.png (each seed a dot against
the paper's value).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import sys
import threading
import time

from omegaconf import OmegaConf

from agents.cli import reports_bad_input, stop_on_signals
from agents.experiments.seed_statistics import describe
from agents.training.selection import BAR_LIFT_MARGIN, BAR_OBJECT_LIFT

LIFT_COLUMNS = ("lift", "shake_12", "shake_15")
COLUMN_TITLES = {"lift": "Lift", "shake_12": "Shake12", "shake_15": "Shake15",
                 "recovery_time": "Recover [s]"}


def run_folder(root, seed, name=None):
  """``root/recipe_s<seed>``, or ``root/recipe_<name>_s<seed>`` for a named variant."""
  return pathlib.Path(root) / (f"recipe_{name}_s{seed}" if name else f"recipe_s{seed}")


def base_folder(branch_from, seed):
  """The run a seed branches from: ``branch_from`` with ``{seed}`` filled
  in (``runs/recipe_armtall_s{seed}``), else ``branch_from/recipe_s<seed>``."""
  if "{seed}" in branch_from:
    return pathlib.Path(branch_from.replace("{seed}", str(seed)))
  return run_folder(branch_from, seed)


def _folder(args, seed):
  return run_folder(args.root, seed, getattr(args, "name", None))


# Between the collector seeds of two draws of the last stage: beyond any run's
# own (the run's seed + 1000 per iteration + one per world).
DRAW_SEED_STRIDE = 10_000_000


def last_stage_draw(config_path, overrides, seed, draw):
  """The overrides that seed the last stage's collectors for its ``draw``-th
  draw (0: the run's seed, nothing to add): ``collector.seed`` for the config's
  last stage and the run's seed kept in every stage before, so that the
  draws share those stages (and branch from them)."""
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  if draw < 0:
    raise ValueError(f"the last stage's draw must be 0 or more, got {draw}")
  if draw == 0:
    return []
  earlier = len(load_config(config_path, overrides).get("curriculum") or ())
  return [f"collector.seed={seed + DRAW_SEED_STRIDE * draw}",
          *(f"curriculum.{i}.collector.seed=null" for i in range(earlier))]


def train_seed(seed, args, progress=True):
  """Trains (or resumes, or skips) one seed's recipe; its folder."""
  base = getattr(args, "branch_from", None)
  overrides = [f"seed={seed}", *args.overrides]
  overrides += last_stage_draw(args.config, overrides, seed, getattr(args, "last_stage_draw", 0))
  return train_run(_folder(args, seed), args.config, overrides, progress,
                   branch_from=None if base is None else base_folder(base, seed))


def train_run(run, config_path, overrides, progress=True, branch_from=None):
  """Trains (or resumes, or skips) the run of ``config_path`` with
  ``overrides`` in the folder ``run``; returns the folder. The run's whole
  config goes to ``run/config.yaml`` (so that ``python -m agents.train
  --resume --config run/config.yaml`` continues it as this would) and its
  wall seconds, stopped stretches included, to ``run/recipe.json`` (counted
  every 30 s while it trains, so that a machine that dies keeps them). A new
  run with ``branch_from`` (a run folder) starts at the end of the last stage
  the two share (:func:`agents.training.branching.branch`; recorded as
  ``branched_from`` in recipe.json); a ValueError where they share none, or
  where ``run`` holds a run of another config. A finished run (its record's
  frames the config's total) is left as it is."""
  from agents.training.branching import (  # pylint: disable=import-outside-toplevel
      branch, first_difference)
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  from agents.training.loop import train  # pylint: disable=import-outside-toplevel
  run = pathlib.Path(run)
  config = load_config(config_path, [*overrides, f"logging.output_dir={run}",
                                     "logging.tensorboard=false"])
  fresh = not (run / "checkpoint.pt").exists()
  if (run / "config.yaml").is_file():  # a run there already: only the same one goes on
    differs = first_difference(load_config(run / "config.yaml"), config)
    if differs is not None:
      raise ValueError(f"{run} holds a run of another config (stage {differs!r} differs): "
                       "give this one a --name, or another --root")
  run.mkdir(parents=True, exist_ok=True)
  record = _record(run)
  if not fresh and record.get("frames") == int(config.collector.total_frames):
    return run  # finished: its config, record and checkpoints stay as they are
  if fresh and branch_from is not None:
    record["branched_from"] = branch(branch_from, config)
    if record["branched_from"] is None:
      raise ValueError(f"this config shares no stage with {branch_from} (a change that "
                       "reaches the first stage): train it from scratch, without --branch-from")
    _write_record(run, record)
  (run / "config.yaml").write_text(OmegaConf.to_yaml(config))
  with _Stopwatch(run, record):  # a stopped stretch's time counts too
    summary = train(config, resume=True, progress=progress)  # returns at once when done
    record.update(frames=summary["frames"], best_iteration=summary.get("best_iteration"))
  return run


def _write_record(run, record):
  """recipe.json, replaced in one rename (never half written)."""
  path = run / "recipe.json"
  tmp = path.with_name(path.name + ".tmp")
  tmp.write_text(json.dumps(record, indent=1) + "\n")
  os.replace(tmp, path)


class _Stopwatch:
  """Adds a stretch's wall seconds to ``record["train_seconds"]`` in
  recipe.json: every ``HEARTBEAT_SECONDS`` while it runs (so that a machine
  that dies mid-stretch loses at most that much of the count) and at its end,
  however it ends."""

  HEARTBEAT_SECONDS = 30.0

  def __init__(self, run, record):
    self._run, self._record = run, record
    self._before = record.get("train_seconds", 0.0)
    self._lock, self._done = threading.Lock(), threading.Event()

  def _write(self):
    with self._lock:
      self._record["train_seconds"] = self._before + time.perf_counter() - self._start
      _write_record(self._run, self._record)

  def _beat(self):
    while not self._done.wait(self.HEARTBEAT_SECONDS):
      self._write()

  def __enter__(self):
    self._start = time.perf_counter()
    self._thread = threading.Thread(target=self._beat, daemon=True)
    self._thread.start()
    return self

  def __exit__(self, *exc):
    self._done.set()
    self._thread.join()
    self._write()
    return False


def _record(run):
  path = run / "recipe.json"
  return json.loads(path.read_text()) if path.exists() else {}


def wall_seconds(run):
  """A run's seconds of training and selection; for a branched run its own
  plus the base's collection and update seconds of the shared iterations
  (their wall time less the workers' starts and checkpoints, about a second
  a restart). None where not recorded."""
  record = _record(run)
  if record.get("train_seconds") is None:
    return None
  return record["train_seconds"] + (record.get("branched_from") or {}).get("prefix_seconds", 0.0)


def evaluate_seed(run, args, progress=True):
  """The reporting evaluations of a run's best.pt (kept when already written)."""
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  from graspsuite.tasks.scenarios import TABLE_I_ROWS  # pylint: disable=import-outside-toplevel
  best = run / "best.pt"
  if not best.exists():
    raise FileNotFoundError(f"{best} is missing: the run chose no snapshot (selection.every 0?)")
  jobs = [("evaluation", TABLE_I_ROWS, {})]
  if args.ycb_root:
    jobs.append(("evaluation_ycb", (), {"ycb_root": str(args.ycb_root)}))
  record = _record(run)
  for name, rows, task_kwargs in jobs:
    output = run / name
    if (output / "evaluation.json").exists():
      continue
    start = time.perf_counter()
    evaluate("trained", str(best), trials=args.trials, seed=args.eval_seed, workers=args.workers,
             rows=rows, props=True, task_kwargs=task_kwargs, output=output, plot=False,
             progress=progress)
    record[f"{name}_seconds"] = time.perf_counter() - start
    _write_record(run, record)


def cells(run):
  """{(part, column): value} of a run's evaluations: part a row or a prop
  (``ycb:`` before a mesh), column lift, shake_12, shake_15 or recovery_time."""
  result = {}
  for name, prefix in (("evaluation", ""), ("evaluation_ycb", "ycb:")):
    path = run / name / "evaluation.json"
    if not path.exists():
      continue
    summary = json.loads(path.read_text())["summary"]
    parts = [(row, values) for row, values in summary["rows"].items()]
    parts += [(f"{prefix}{prop}", values) for prop, values in summary["props"].items()]
    for part, values in parts:
      for column in LIFT_COLUMNS + ("recovery_time",):
        if values.get(column) is not None:
          result[(part, column)] = float(values[column])
  return result


def spread_table(seed_cells):
  """[(part, column, per-seed values, description)] of every cell all seeds have."""
  shared = set.intersection(*(set(c) for c in seed_cells.values()))
  order = list(next(iter(seed_cells.values())))
  rows = []
  for key in [k for k in order if k in shared]:
    values = [seed_cells[seed][key] for seed in seed_cells]
    rows.append((key[0], key[1], values, describe(values)))
  return rows


def _paper(part, column):
  from agents.evaluation.protocol import PAPER_TABLE_I  # pylint: disable=import-outside-toplevel
  if part not in PAPER_TABLE_I:
    return None
  index = {"lift": 0, "shake_12": 1, "shake_15": 2, "recovery_time": 3}[column]
  value = PAPER_TABLE_I[part][index]
  return None if value is None else (value / 100 if index < 3 else value)


# What a seed's selected policy must reach on the reporting seeds (the
# recipe's acceptance bar, docs/training.md "Across seeds"; the lift margin
# and the objects' lift are agents.training.selection's, which its ``bar``
# criterion reads on the selection seeds).
BAR_RECOVERY_SECONDS = 1.0  # every re-grasp row's mean recovery
BAR_WALL_SECONDS = 3600.0   # training and selection on 2 cores
BAR_CRITERIA = ("lift within 5 points of the paper", "recovery under 1 s", "objects at 85 %",
                "wall time under 60 min")


def _points(value):
  return round(100 * value)  # cells compare as the tables print them, in whole percent


def lift_bar(part):
  """The least lift the bar asks of ``part``, in whole percent: a Table I row's
  paper lift less 5 points, an object's (stand-in or ``ycb:`` mesh) 85."""
  paper = _paper(part, "lift")
  return _points(BAR_OBJECT_LIFT if paper is None else paper - BAR_LIFT_MARGIN)


def below_bar(part, lift):
  """Whether a lift rate of ``part`` falls below :func:`lift_bar`, as the
  tables print it (in whole percent)."""
  return _points(lift) < lift_bar(part)


def bar(cells, wall_seconds=None):
  """One seed's cells against the bar: {criterion: (met, what falls short)};
  ``met`` is None where the cells (or the wall time) are missing."""
  from agents.evaluation.protocol import PAPER_TABLE_I  # pylint: disable=import-outside-toplevel
  rows = [part for part, column in cells if column == "lift" and part in PAPER_TABLE_I]
  objects = [part for part, column in cells if column == "lift" and part not in PAPER_TABLE_I]
  short_lift = [f"{row} {_points(cells[(row, 'lift')])} %" for row in rows
                if below_bar(row, cells[(row, "lift")])]
  slow = [f"{row} {cells[(row, 'recovery_time')]:.2f} s" for row in rows
          if (row, "recovery_time") in cells
          and cells[(row, "recovery_time")] >= BAR_RECOVERY_SECONDS]
  short_object = [f"{part} {_points(cells[(part, 'lift')])} %" for part in objects
                  if below_bar(part, cells[(part, "lift")])]
  at_paper = sum(_points(cells[(row, column)]) >= _points(_paper(row, column))
                 for row in rows for column in LIFT_COLUMNS if (row, column) in cells)
  total = sum((row, column) in cells for row in rows for column in LIFT_COLUMNS)
  slow_run = wall_seconds is not None and wall_seconds > BAR_WALL_SECONDS
  verdicts = ((not short_lift if rows else None, short_lift),
              (not slow if rows else None, slow),
              (not short_object if objects else None, short_object),
              (None if wall_seconds is None else not slow_run,
               [f"{wall_seconds / 60:.0f} min"] if slow_run else []))
  return dict(zip(BAR_CRITERIA, verdicts)), (at_paper, total)


def bar_lines(seed_cells, seed_seconds=None):
  """The markdown table of every seed against the bar."""
  seed_seconds = seed_seconds or {}
  lines = ["| seed | " + " | ".join(BAR_CRITERIA) + " | cells at or above the paper |",
           "|---|" + "---|" * (len(BAR_CRITERIA) + 1)]
  for seed, cells_of_seed in seed_cells.items():
    criteria, (at_paper, total) = bar(cells_of_seed, seed_seconds.get(seed))
    shown = []
    for met, short in criteria.values():
      shown.append("?" if met is None else "yes" if met else "no: " + ", ".join(short))
    lines.append(f"| {seed} | " + " | ".join(shown) + f" | {at_paper} of {total} |")
  return lines


def write_outputs(seed_cells, output, seed_seconds=None):
  """seeds.csv, seeds.md and seeds.png in ``output``; ``seed_seconds``: each
  seed's wall seconds of training and selection, for the bar."""
  output = pathlib.Path(output)
  output.mkdir(parents=True, exist_ok=True)
  table = spread_table(seed_cells)
  seeds = list(seed_cells)
  with (output / "seeds.csv").open("w", newline="") as handle:
    writer = csv.writer(handle)
    writer.writerow(["part", "column", *[f"seed_{s}" for s in seeds], "mean", "iqm",
                     "iqm_low", "iqm_high", "paper"])
    for part, column, values, d in table:
      writer.writerow([part, column, *[f"{v:.4f}" for v in values], f"{d['mean']:.4f}",
                       f"{d['iqm']:.4f}", f"{d['low']:.4f}", f"{d['high']:.4f}",
                       "" if _paper(part, column) is None else _paper(part, column)])

  def fmt(column, value):
    return f"{value:.2f} s" if column == "recovery_time" else f"{100 * value:.0f} %"

  lines = ["| cell | " + " | ".join(f"seed {s}" for s in seeds)
           + " | mean | IQM [95 % interval] | paper |",
           "|---|" + "---|" * (len(seeds) + 3)]
  for part, column, values, d in table:
    paper = _paper(part, column)
    lines.append(f"| {part} {COLUMN_TITLES[column]} | " + " | ".join(fmt(column, v) for v in values)
                 + f" | {fmt(column, d['mean'])} | {fmt(column, d['iqm'])} "
                 f"[{fmt(column, d['low'])}, {fmt(column, d['high'])}] | "
                 + ("" if paper is None else fmt(column, paper)) + " |")
  lines += ["", "Against the bar (docs/training.md, \"Across seeds\"; ? where a seed "
            "lacks the cells or its wall time):", "", *bar_lines(seed_cells, seed_seconds)]
  (output / "seeds.md").write_text("\n".join(lines) + "\n")
  _plot(table, seeds, output / "seeds.png")
  return output


def _plot(table, seeds, path):
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  lifts = [(part, values) for part, column, values, _ in table if column == "lift"]
  recoveries = [(part, values) for part, column, values, _ in table if column == "recovery_time"]
  figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4), width_ratios=(3, 1))
  for axis, entries, column, unit in ((left, lifts, "lift", 100), (right, recoveries,
                                                                  "recovery_time", 1)):
    for k, (part, values) in enumerate(entries):
      axis.scatter([k] * len(values), [unit * v for v in values], color="tab:blue", s=18,
                   zorder=3, label="a seed" if k == 0 else None)
      paper = _paper(part, column)
      if paper is not None:
        axis.scatter([k], [unit * paper], marker="_", s=400, color="tab:red", zorder=4,
                     label="paper" if k == 0 else None)
      # The bar (bar()): a Table I lift within 5 points of the paper's, an
      # object at 85 %, a recovery under 1 s.
      least = (BAR_RECOVERY_SECONDS if column == "recovery_time" else
               BAR_OBJECT_LIFT if paper is None else paper - BAR_LIFT_MARGIN)
      axis.hlines(unit * least, k - 0.3, k + 0.3, colors="tab:orange", linestyles="--",
                  zorder=2, label="the bar" if k == 0 else None)
    axis.set_xticks(range(len(entries)), [part for part, _ in entries], rotation=60, ha="right",
                    fontsize=8)
    axis.grid(alpha=0.3)
  left.set_ylabel("lift [%]")
  right.set_ylabel("recovery [s]")
  left.legend(fontsize=8, loc="lower left")
  figure.suptitle(f"The recipe on seeds {', '.join(map(str, seeds))}: best.pt of each, "
                  "reporting seeds")
  figure.tight_layout()
  figure.savefig(path, dpi=110)
  plt.close(figure)


def parse_args(argv=None):
  """The command line's arguments (argparse exits 2 on bad ones)."""
  from agents.training.config import DEFAULT_CONFIG  # pylint: disable=import-outside-toplevel
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.recipe",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
  parser.add_argument("--config", default=str(DEFAULT_CONFIG))
  parser.add_argument("--root", default="runs", help="where recipe_s<seed>/ goes")
  parser.add_argument("--name", default=None,
                      help="a variant's name: its seeds go to ROOT/recipe_<name>_s<seed>/")
  parser.add_argument("--trials", type=int, default=100)
  parser.add_argument("--eval-seed", type=int, default=1000)
  parser.add_argument("--workers", type=int, default=2)
  parser.add_argument("--ycb-root", default=None, help="also evaluate on the real YCB meshes")
  parser.add_argument("--output", default=None,
                      help="where seeds.md/.csv/.png go (docs/recipe, or docs/recipe_<name> for "
                           "a variant)")
  parser.add_argument("--branch-from", default=None,
                      help="the runs to branch from: a root holding recipe_s<seed>/, or a folder "
                           "with {seed} (runs/recipe_armtall_s{seed}); each new seed starts at "
                           "the end of the last stage its run there shares with this config")
  parser.add_argument("--last-stage-draw", type=int, default=0, metavar="K",
                      help="draw the last stage anew: its collectors (episodes, sampling noise) "
                           "seeded otherwise for K > 0, the stages before as the run's seed "
                           "trains them (with --branch-from, from the same start)")
  parser.add_argument("--no-train", action="store_true",
                      help="only evaluate and tabulate the seeds already trained")
  parser.add_argument("--no-progress", action="store_true")
  parser.add_argument("overrides", nargs="*", help="dotted config overrides for every seed")
  args = parser.parse_args(argv)
  if args.trials < 1:
    parser.error("--trials must be at least 1")
  if args.last_stage_draw < 0:
    parser.error("--last-stage-draw must be 0 or more")
  if args.eval_seed < 1000:
    parser.error("--eval-seed must be 1000 or more: seeds below are for selection")
  if args.output is None:
    args.output = "docs/recipe" if args.name is None else f"docs/recipe_{args.name}"
  return args


@reports_bad_input("python -m agents.experiments.recipe")
def main(argv=None):
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  from agents.training.curriculum import shadowed  # pylint: disable=import-outside-toplevel
  args = parse_args(argv)
  for message in shadowed(load_config(args.config, args.overrides), args.overrides):
    print(f"python -m agents.experiments.recipe: warning: {message}", file=sys.stderr)
  progress = not args.no_progress
  seed_cells, seed_seconds = {}, {}
  with stop_on_signals():
    for seed in args.seeds:
      run = _folder(args, seed) if args.no_train else train_seed(seed, args, progress)
      evaluate_seed(run, args, progress)
      seed_cells[seed] = cells(run)
      seed_seconds[seed] = wall_seconds(run)
  output = write_outputs(seed_cells, args.output, seed_seconds)
  print((output / "seeds.md").read_text())
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
