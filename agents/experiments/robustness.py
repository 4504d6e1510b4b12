"""The robustness sweep: lift rates as one factor of the world moves away from nominal.

  python -m agents.experiments.robustness                       # the shipped policy and the scripted baseline
  python -m agents.experiments.robustness --policy randomised=runs/x/best.pt --factors object_mass

For each factor alone (:data:`SWEEP`: ranges wider than training's), at
each of its values, every policy runs the static and dynamic re-grasp rows
with the lift test, ``--trials`` trials each on the reporting seeds
(``--seed`` 1000 on), the factor fixed at that value
(``task_kwargs={"randomization": {factor: [v, v]}}``,
:mod:`graspsuite.tasks.randomization`). It writes ``robustness.csv`` (one
line a policy, factor, value and row) and ``robustness.png`` (a panel a
factor: lift rate against the value, a line a policy and row) to
``--output``. A point already in the CSV is not run again, so a killed sweep
goes on where it stopped; each line names what measured it (the
checkpoint's SHA-256, the trials and the first seed), and a label's lines
measured otherwise (another shipped policy, say) are dropped and run anew.

One more line of the sweep moves mass, friction and key-point noise together
(``mass_friction_noise``, :data:`TOGETHER`), through the middle of the
ranges the robustness bar names to their hardest corner.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import pathlib
import tempfile

from agents.cli import reports_bad_input, stop_on_signals

# The factors and their values: from below to above training's ranges
# (mass 0.3-2.2 kg of the 0.926 kg cube, friction x0.3-2.5, sigma 0-6 cm,
# finger torque x0.6-1, visible key points 13 down to 4, latency 0-60 ms, size x0.7-1.3).
SWEEP = {
  "object_mass": (0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 2.4),
  "friction": (0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5),
  "key_point_noise": (0.0, 0.01, 0.02, 0.04, 0.06),
  "finger_torque": (0.6, 0.7, 0.8, 0.9, 1.0),
  "push_force": (0.5, 1.0, 1.5, 2.0),
  "visible_key_points": (4, 6, 9, 13),
  "action_latency": (0, 1, 2, 3),
  "observation_latency": (0, 1, 2, 3),
  "object_size": (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3),
  "mass_friction_noise": (0.0, 0.25, 0.5, 0.75, 1.0),
}
# The factors that move together along "mass_friction_noise", each from its
# value at t = 0 to its value at t = 1: from the light, grippy, noiseless
# corner of the ranges the robustness bar names (mass x0.5-2, friction
# x0.4-2, sigma 0-6 cm) to the heavy, slippery, noisy one; t = 0.5 is the
# middle of every range at once (x1.25, x1.2, 0.03 m).
TOGETHER = {"object_mass": (0.5, 2.0), "friction": (2.0, 0.4), "key_point_noise": (0.0, 0.06)}
# What the x axis reads for each factor.
UNITS = {"object_mass": "× 0.926 kg", "friction": "× nominal", "key_point_noise": "σ [m]",
         "finger_torque": "× 2 N·m", "push_force": "× nominal (the move-out push)",
         "visible_key_points": "visible key points of 27",
         "action_latency": "control steps of 20 ms",
         "observation_latency": "control steps of 20 ms",
         "object_size": "× nominal lengths",
         "mass_friction_noise": "t: mass ×0.5→2, friction ×2→0.4, σ 0→6 cm"}
# The value the figure marks in each panel: the unvaried task's (1 where not
# listed), the middle of the ranges for the factors moved together.
NOMINAL = {"key_point_noise": 0.02, "visible_key_points": 13, "action_latency": 0,
           "observation_latency": 0, "mass_friction_noise": 0.5}
ROWS = ("static", "dynamic_regrasp")
PANELS_A_ROW = 5  # the figure wraps after this many factors
FIELDS = ("policy", "checkpoint_sha256", "factor", "value", "row", "trials", "seed", "lift")
SHA_LENGTH = 12  # hex digits of the checkpoint's SHA-256 a line keeps


def read_points(path):
  """{(policy, factor, value, row): row of the CSV} already measured."""
  if not path.exists():
    return {}
  with path.open() as stream:
    return {(r["policy"], r["factor"], float(r["value"]), r["row"]): r
            for r in csv.DictReader(stream)}


def randomization_at(factor, value):
  """The task's ``randomization`` kwarg that fixes ``factor`` at ``value``."""
  if factor == "mass_friction_noise":
    return {name: [start + value * (end - start)] * 2
            for name, (start, end) in TOGETHER.items()}
  return {factor: [value, value]}


def policy_identity(kind, checkpoint):
  """What names a policy's measurements: the first digits of its checkpoint's
  SHA-256 (the shipped one where ``checkpoint`` is None), or its kind."""
  if kind != "trained":
    return kind
  from agents.evaluation import policies  # pylint: disable=import-outside-toplevel
  data = pathlib.Path(checkpoint or policies.SHIPPED_CHECKPOINT).read_bytes()
  return hashlib.sha256(data).hexdigest()[:SHA_LENGTH]


def drop_stale(path, measured_by):
  """Removes from the CSV every line of a label in ``measured_by`` ({label:
  (identity, trials, seed)}) that another policy, trial count or seed
  measured; the labels whose lines went."""
  if not path.exists():
    return []
  with path.open() as stream:
    reader = csv.DictReader(stream)
    lines = list(reader)
    header = tuple(reader.fieldnames or ())
  def stale(line):
    wanted = measured_by.get(line["policy"])
    return wanted is not None and (line.get("checkpoint_sha256"), int(line["trials"]),
                                   int(line["seed"])) != wanted
  kept, gone = [], []
  for line in lines:
    (gone if stale(line) else kept).append(line)
  if not gone and header == FIELDS:
    return []
  with path.open("w", newline="") as stream:
    writer = csv.DictWriter(stream, fieldnames=FIELDS, restval="", extrasaction="ignore")
    writer.writeheader()  # the current columns (an older CSV lacked the checkpoint's)
    writer.writerows(kept)
  return sorted({line["policy"] for line in gone})


def _append(path, rows):
  new = not path.exists()
  with path.open("a", newline="") as stream:
    writer = csv.DictWriter(stream, fieldnames=FIELDS)
    if new:
      writer.writeheader()
    writer.writerows(rows)


def sweep(policies, factors, trials, seed, output, workers=2, mount="arm", progress=True):
  """Runs every (policy, factor, value) point not yet in ``output/robustness.csv``;
  the CSV's rows. ``policies``: {label: (policy kind, checkpoint or None)}."""
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  output = pathlib.Path(output)
  output.mkdir(parents=True, exist_ok=True)
  path = output / "robustness.csv"
  identities = {label: policy_identity(kind, checkpoint)
                for label, (kind, checkpoint) in policies.items()}
  for label in drop_stale(path, {label: (identity, trials, seed)
                                 for label, identity in identities.items()}):
    print(f"{label}: its points in {path} were measured by another policy or on other "
          "trials; measuring them again", flush=True)
  done = read_points(path)
  for label, (kind, checkpoint) in policies.items():
    for factor in factors:
      for value in SWEEP[factor]:
        if all((label, factor, float(value), row) in done for row in ROWS):
          continue
        task_kwargs = {"mount": mount, "test": "lift",
                       "randomization": randomization_at(factor, value)}
        with tempfile.TemporaryDirectory() as scratch:
          summary = evaluate(kind, checkpoint, trials, seed, workers, ROWS,
                             task_kwargs=task_kwargs, output=scratch, plot=False,
                             progress=progress)
        rows = [{"policy": label, "checkpoint_sha256": identities[label], "factor": factor,
                 "value": value, "row": row,
                 "trials": trials, "seed": seed, "lift": summary["rows"][row]["lift"]}
                for row in ROWS]
        _append(path, rows)
        print(f"{label} {factor}={value}: " + ", ".join(
            f"{r['row']} {float(r['lift']):.0%}" for r in rows), flush=True)
  plot(path, output / "robustness.png")
  return list(read_points(path).values())


def plot(csv_path, figure_path):
  """One panel a factor: lift rate against its value, a line a policy and row."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  points = list(read_points(csv_path).values())
  factors = [f for f in SWEEP if any(p["factor"] == f for p in points)]
  columns = min(len(factors), PANELS_A_ROW)
  lines = -(-len(factors) // columns)
  figure, axes = plt.subplots(lines, columns, figsize=(3.6 * columns, 3.2 * lines),
                              squeeze=False)
  panels = axes.ravel()
  for axis, factor in zip(panels, factors):
    for label in dict.fromkeys(p["policy"] for p in points):
      for row, style in zip(ROWS, ("-", "--")):
        line = sorted((float(p["value"]), float(p["lift"])) for p in points
                      if p["policy"] == label and p["factor"] == factor and p["row"] == row)
        if line:
          axis.plot(*zip(*line), style, marker="o", markersize=3,
                    label=f"{label}, {row.replace('_', ' ')}")
    axis.axvline(NOMINAL.get(factor, 1.0), color="0.7", linewidth=0.8)
    axis.set_title(factor.replace("_", " "))
    axis.set_xlabel(UNITS[factor], fontsize=8 if len(UNITS[factor]) > 30 else None)
    axis.set_ylim(-0.03, 1.03)
  for axis in panels[len(factors):]:
    axis.set_visible(False)
  for axis in axes[:, 0]:
    axis.set_ylabel("lift rate")
  panels[len(factors) - 1].legend(fontsize=7, loc="lower left")
  figure.tight_layout()
  figure.savefig(figure_path, dpi=110)
  plt.close(figure)


def parse_policy(text):
  """``label=checkpoint`` (a trained policy), ``shipped`` or ``scripted``."""
  if text == "shipped":
    return "shipped", ("trained", None)
  if text == "scripted":
    return "scripted", ("scripted", None)
  label, separator, checkpoint = text.partition("=")
  if not separator or not label or not checkpoint:
    raise argparse.ArgumentTypeError(
        f"a policy is shipped, scripted or label=checkpoint, got {text!r}")
  return label, ("trained", checkpoint)


def parse_args(argv=None):
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.robustness",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("--policy", dest="policies", type=parse_policy, nargs="+",
                      default=[parse_policy("shipped"), parse_policy("scripted")],
                      help="shipped, scripted or label=checkpoint (default: shipped scripted)")
  parser.add_argument("--factors", nargs="+", default=list(SWEEP), choices=list(SWEEP))
  parser.add_argument("--trials", type=int, default=50)
  parser.add_argument("--seed", type=int, default=1000)
  parser.add_argument("--workers", type=int, default=2)
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--output", default="docs/robustness")
  parser.add_argument("--no-progress", action="store_true")
  args = parser.parse_args(argv)
  if args.trials < 1:
    parser.error("--trials must be at least 1")
  if args.seed < 1000:
    parser.error("--seed must be 1000 or more: seeds below are for selection")
  labels = [label for label, _ in args.policies]
  if len(set(labels)) != len(labels):
    parser.error(f"two policies share a label: {labels}")
  return args


@reports_bad_input("python -m agents.experiments.robustness")
def main(argv=None):
  args = parse_args(argv)
  with stop_on_signals():
    sweep(dict(args.policies), args.factors, args.trials, args.seed, args.output,
          args.workers, args.mount, progress=not args.no_progress)
  print(f"wrote {pathlib.Path(args.output) / 'robustness.csv'} and robustness.png")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
