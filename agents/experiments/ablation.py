"""The paper's ablation (its Table II): the recipe trained without one part
at a time, and which capabilities each policy shows.

    python -m agents.experiments.ablation [--variants ...] [--seeds 0 1] [--frames 4800000]
        [--trials 50] [--root runs] [--output docs/ablation] [key=value ...]

Each variant is the recipe (the default config) with one change, trained at
the same fixed budget (``--frames``: the recipe's stages scaled to it, the
same selection rule; 4.8 M by default, the least at which the control
showed all four capabilities on seeds 0 and 1, where 3 M missed re-grasp on
seed 1: docs/ablation.md) in ``ROOT/ablation_<variant>_s<seed>/``:

* ``full``: nothing removed (the control; it must show all four);
* ``no_dist_tips``, ``no_vector``, ``no_topology``, ``no_contact``,
  ``no_obj_vel``, ``no_collision``: that reward term's weight 0 in every
  stage (not a changed reward scale);
* ``no_initial_states``: beta 1, every episode from the random placement.

Each run's best.pt is evaluated on the static, close-finger and shallow
re-grasp rows (``--trials`` trials a row from seed 1000, the lift test),
and its capabilities (agents.evaluation.capabilities) and behaviour
measures (agents.evaluation.behaviour) go to ``--output``/table2.md and
table2.csv beside the paper's marks; ``--output``/terms.png draws each
reward term's learning curves, every variant against the control
(agents.experiments.term_curves). Run again, it goes on where it
stopped: finished runs are not trained again, written evaluations are kept.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib

from agents.cli import reports_bad_input, stop_on_signals
from agents.evaluation.behaviour import MEASURES, mean_measures
from agents.evaluation.capabilities import CAPABILITIES, capability_rates, marks
from agents.experiments.recipe import train_run
from agents.experiments.term_curves import plot_term_curves

TERMS = ("dist_tips", "vector", "topology", "contact", "obj_vel", "collision")
VARIANTS = ("full",) + tuple(f"no_{term}" for term in TERMS) + ("no_initial_states",)
# The paper's Table II: Reach, Grasp, Re-grasp, Lift of each policy.
PAPER_MARKS = {
    "full": (True, True, True, True),
    "no_dist_tips": (False, False, False, False),
    "no_vector": (True, False, False, False),
    "no_topology": (True, False, False, False),
    "no_contact": (True, False, False, False),
    "no_obj_vel": (True, True, True, True),
    "no_collision": (True, True, False, True),
    "no_initial_states": (True, True, False, True),
}
EVALUATION_ROWS = ("static", "close_finger_regrasp", "shallow_regrasp")


def variant_overrides(variant, frames, config):
  """The overrides that make ``variant`` of ``config`` (a loaded config) at a
  budget of ``frames``: the stages' ends scaled to it (whole batches), and the
  variant's removal in the config and in every stage that sets it."""
  if variant not in VARIANTS:
    raise ValueError(f"unknown variant {variant!r}; valid: {', '.join(VARIANTS)}")
  total, batch = int(config.collector.total_frames), int(config.collector.frames_per_batch)
  overrides = [f"collector.total_frames={frames}"]
  stages = list(config.get("curriculum") or ())
  for k, stage in enumerate(stages):
    end = max(batch, round(int(stage.until_frames) * frames / total / batch) * batch)
    overrides.append(f"curriculum.{k}.until_frames={end}")
  if variant.startswith("no_") and variant[3:] in TERMS:
    term = variant[3:]
    overrides.append(f"env.task_kwargs.reward_weights.{term}=0.0")
    for k, stage in enumerate(stages):
      weights = (stage.get("task_kwargs") or {}).get("reward_weights") or {}
      if term in weights:
        overrides.append(f"curriculum.{k}.task_kwargs.reward_weights.{term}=0.0")
  elif variant == "no_initial_states":
    overrides.append("env.task_kwargs.beta=1.0")
    for k, stage in enumerate(stages):
      if "beta" in (stage.get("task_kwargs") or {}):
        overrides.append(f"curriculum.{k}.task_kwargs.beta=1.0")
  return overrides


def run_folder(root, variant, seed):
  return pathlib.Path(root) / f"ablation_{variant}_s{seed}"


def evaluate_run(run, trials, seed, workers, progress=True):
  """The capability evaluation of a run's best.pt (kept when already written);
  its trial records."""
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  output = run / "capabilities"
  if not (output / "evaluation.json").exists():
    evaluate("trained", str(run / "best.pt"), trials=trials, seed=seed, workers=workers,
             rows=EVALUATION_ROWS, task_kwargs={"test": "lift"}, output=output, plot=False,
             progress=progress)
  return json.loads((output / "evaluation.json").read_text())["trials"]


def table(results):
  """Rows of Table II: (variant, seed or 'mean', rates, marks, behaviour means)
  from {variant: {seed: records}}."""
  rows = []
  for variant, by_seed in results.items():
    seed_rates = {}
    for seed, records in by_seed.items():
      rates = capability_rates(records)
      behaviour = mean_measures([r["behaviour"] for r in records if r["row"] == "static"])
      seed_rates[seed] = rates
      rows.append((variant, seed, rates, marks(rates), behaviour))
    mean = {name: _mean([rates[name] for rates in seed_rates.values()]) for name in CAPABILITIES}
    rows.append((variant, "mean", mean, marks(mean), None))
  return rows


def _mean(values):
  values = [float(v) for v in values if v is not None]
  return sum(values) / len(values) if values else None


def write_outputs(results, output, runs=None):
  """table2.md and table2.csv in ``output``; with ``runs`` ({variant: [run
  folders]}) also terms.png, each reward term's learning curves
  (agents.experiments.term_curves)."""
  output = pathlib.Path(output)
  output.mkdir(parents=True, exist_ok=True)
  if runs:
    plot_term_curves(runs, output / "terms.png")
  rows = table(results)
  with (output / "table2.csv").open("w", newline="") as handle:
    writer = csv.writer(handle)
    writer.writerow(["variant", "seed", *CAPABILITIES, *[f"mark_{c}" for c in CAPABILITIES],
                     *[f"paper_{c}" for c in CAPABILITIES], *MEASURES])
    for variant, seed, rates, mark, behaviour in rows:
      writer.writerow([variant, seed, *[_cell(rates[c]) for c in CAPABILITIES],
                       *[int(bool(mark[c])) for c in CAPABILITIES],
                       *[int(m) for m in PAPER_MARKS[variant]],
                       *[_cell((behaviour or {}).get(m)) for m in MEASURES]])
  lines = ["| variant | Reach | Grasp | Re-grasp | Lift | paper |", "|---|---|---|---|---|---|"]
  for variant, seed, rates, mark, _ in rows:
    if seed != "mean":
      continue
    cells = ["—" if rates[c] is None else f"{100 * rates[c]:.0f} % {'✓' if mark[c] else '✗'}"
             for c in CAPABILITIES]
    paper = " ".join("✓" if m else "✗" for m in PAPER_MARKS[variant])
    lines.append(f"| {variant} | " + " | ".join(cells) + f" | {paper} |")
  (output / "table2.md").write_text("\n".join(lines) + "\n")
  return output


def _cell(value):
  return "" if value is None else f"{float(value):.4f}"


@reports_bad_input("python -m agents.experiments.ablation")
def main(argv=None):
  # pylint: disable-next=import-outside-toplevel
  from agents.training.config import DEFAULT_CONFIG, load_config
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.ablation",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
  parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
  parser.add_argument("--frames", type=int, default=4_800_000)
  parser.add_argument("--trials", type=int, default=50)
  parser.add_argument("--eval-seed", type=int, default=1000)
  parser.add_argument("--workers", type=int, default=2)
  parser.add_argument("--root", default="runs")
  parser.add_argument("--output", default="docs/ablation")
  parser.add_argument("--no-progress", action="store_true")
  parser.add_argument("overrides", nargs="*", help="dotted config overrides for every run")
  args = parser.parse_args(argv)
  if args.frames < 1 or args.trials < 1:
    parser.error("--frames and --trials must be positive")
  config = load_config(DEFAULT_CONFIG, args.overrides)
  results, runs = {}, {}
  with stop_on_signals():
    for variant in args.variants:
      for seed in args.seeds:
        run = run_folder(args.root, variant, seed)
        train_run(run, DEFAULT_CONFIG, [f"seed={seed}", *args.overrides,
                                        *variant_overrides(variant, args.frames, config)],
                  not args.no_progress)
        results.setdefault(variant, {})[seed] = evaluate_run(
            run, args.trials, args.eval_seed, args.workers, not args.no_progress)
        runs.setdefault(variant, []).append(run)
  output = write_outputs(results, args.output, runs)
  print((output / "table2.md").read_text())
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
