"""Where a dynamic row's push leaves the object, and whether the hand can reach it there.

    python -m agents.experiments.push_reach [--row dynamic_8n] [--trials 100] [--seed 1000]
        [--checkpoint PATH] [--evaluation LABEL=runs/x/evaluation/evaluation.json ...]
        [--world FACTOR=VALUE ...] [--no-reach] [--output docs/push_reach]

A dynamic row pushes the object at t = 0, while the hand is at home. For
each trial seed of ``--row`` the push first acts on a passive hand, held at
home with its fingers open: the object either leaves the workspace (the
task's object bounds) or comes to rest, :data:`PASSIVE_SECONDS` after the
start. At each rest the policy (``--checkpoint``, default the shipped one)
then runs a static trial with the lift test, the object stood at that rest
(the task's ``object_workspace`` fixed there, its yaw the seed's draw): the
rest is *in reach* where it lifts. Each seed falls in one class:

- ``left``: the push alone takes the object out of the workspace;
- ``out_of_reach``: it stops where the policy does not lift it from rest;
- ``in_reach``: it stops where the policy lifts it.

``--no-reach`` skips the policy's trials: the classes are then ``left`` and
``stays``. ``--world`` fixes factors of :mod:`graspsuite.tasks.randomization`
for both passes (``--world object_mass=1.08 friction=1.2``: a 1.0 kg cube on
a floor of 0.6), to see what another world does to the row.

A policy that lifts in every ``in_reach`` trial and in no other reads the
row's *reach rate*. It can do better by catching the object before it
stops, or worse by losing one it could reach. With ``--evaluation`` (an
``evaluation.json`` of ``python -m agents.evaluate`` on the same seeds) the
table gives that policy's trials of the row by class and outcome: lifted,
dropped, lost out of the workspace.

Writes ``push_reach.csv`` (a seed a line: start, end, class, slide),
``push_reach.md`` and ``push_reach.png`` (the rests on the workspace, a
colour a class, a cross where an evaluated policy did not lift) to
``--output``.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib

import numpy as np
from tqdm import tqdm

from agents.cli import reports_bad_input, stop_on_signals
from graspsuite.tasks.grasp import OBJECT_BOUNDS_X, OBJECT_BOUNDS_Y
from graspsuite.tasks.randomization import FACTORS, SCALE_FACTORS

# How long the passive hand waits for the pushed object: the 0.3 s push and
# the slide after it (an 8 N push on the 0.926 kg cube stops within 0.7 s).
PASSIVE_SECONDS = 1.5
# The passive hand: no motion, fingers held open (v_x, v_y, yaw rate, torques).
PASSIVE_ACTION = np.array([0.0, 0.0, 0.0, -1.0, -1.0, -1.0])
CLASSES = ("left", "out_of_reach", "in_reach")
STAYS = "stays"  # the class of an object that stays, where reach was not measured
CLASS_TITLES = {"left": "left the workspace", "out_of_reach": "out of reach",
                "in_reach": "in reach", STAYS: "stays"}
FIELDS = ("seed", "start_x", "start_y", "end_x", "end_y", "class", "slide")


def world_kwargs(world):
  """The task kwargs that fix each factor of ``world`` ({factor: value})."""
  return {"randomization": {k: [v, v] for k, v in world.items()}} if world else {}


def passive_rests(row, seeds, mount="arm", world=None, progress=True):
  """[{seed, start, end, left}] of ``row``'s push on a passive hand: the
  object's start and its rest (``end``; where it left the workspace if
  ``left``), xy in metres."""
  from graspsuite import suite  # pylint: disable=import-outside-toplevel
  env = suite.load("grasp", row, seed=0,
                   task_kwargs={"test": "lift", "mount": mount, "privileged_observables": True,
                                **world_kwargs(world)})
  steps = int(round(PASSIVE_SECONDS / env.control_timestep()))
  rests = []
  for seed in tqdm(seeds, desc="passive pushes", disable=not progress):
    env.random_state.seed(seed)
    timestep = env.reset()
    start = np.array(timestep.observation["privileged/object_position"]).ravel()[:2]
    for _ in range(steps):
      timestep = env.step(PASSIVE_ACTION)
      if timestep.last():
        break
    left = env.task.episode_metrics["terminated_by"] == "object_left_workspace"
    end = np.array(timestep.observation["privileged/object_position"]).ravel()[:2]
    rests.append({"seed": seed, "start": start, "end": end, "left": left})
  return rests


def lifts_from_rest(policy, rests, mount="arm", world=None, progress=True):
  """{seed: True where ``policy`` lifts the object stood at the seed's rest}
  (static row, lift test; seeds whose object left are skipped)."""
  from graspsuite import suite  # pylint: disable=import-outside-toplevel
  env = suite.load("grasp", "static", seed=0,
                   task_kwargs={"test": "lift", "mount": mount, **world_kwargs(world)})
  lifted = {}
  for rest in tqdm([r for r in rests if not r["left"]], desc="lifts from rest",
                   disable=not progress):
    (x, y), seed = rest["end"], rest["seed"]
    env.task.object_workspace = ((x, x), (y, y))
    env.random_state.seed(seed)
    policy.reset()
    timestep = env.reset()
    while not timestep.last():
      timestep = env.step(policy(timestep.observation))
    lifted[seed] = bool(env.task.episode_metrics["lift"])
  return lifted


def classify(rests, lifted=None):
  """The CSV's rows: each seed's start, end, class and slide; without
  ``lifted`` (reach not measured) an object that stays is ``stays``."""
  rows = []
  for rest in rests:
    if rest["left"]:
      kind = "left"
    elif lifted is None:
      kind = STAYS
    else:
      kind = "in_reach" if lifted[rest["seed"]] else "out_of_reach"
    start, end = rest["start"], rest["end"]
    rows.append({"seed": rest["seed"], "start_x": round(float(start[0]), 4),
                 "start_y": round(float(start[1]), 4), "end_x": round(float(end[0]), 4),
                 "end_y": round(float(end[1]), 4), "class": kind,
                 "slide": round(float(np.linalg.norm(end - start)), 4)})
  return rows


def outcome(trial):
  """A trial's end as the table counts it: lifted, or why it ended without."""
  if trial["lift"]:
    return "lifted"
  return {"object_left_workspace": "left the workspace"}.get(trial["terminated_by"],
                                                            str(trial["terminated_by"]))


def policy_trials(path, row):
  """{seed: trial record} of ``row`` in an evaluation.json."""
  with open(path, encoding="utf-8") as stream:
    trials = json.load(stream)["trials"]
  found = {t["seed"]: t for t in trials if t["row"] == row and t.get("prop") is None}
  if not found:
    raise ValueError(f"{path} holds no trial of {row}")
  return found


def classes_of(rows):
  """The classes a table of ``rows`` has: :data:`CLASSES`, or left and
  :data:`STAYS` where reach was not measured."""
  return ("left", STAYS) if any(r["class"] == STAYS for r in rows) else CLASSES


def cross_table(rows, trials):
  """{class: {outcome: count}} of one policy's trials on the seeds of ``rows``."""
  missing = sorted(r["seed"] for r in rows if r["seed"] not in trials)
  if missing:
    raise ValueError(f"the evaluation lacks seeds {missing[:5]}... of the push table: "
                     "evaluate the same seeds (--seed, --trials)")
  table = {kind: {} for kind in classes_of(rows)}
  for r in rows:
    end = outcome(trials[r["seed"]])
    table[r["class"]][end] = table[r["class"]].get(end, 0) + 1
  return table


def markdown(rows, row, reach_label, tables, world=None):
  """The class counts and slides and, per evaluated policy, its outcomes by class."""
  classes = classes_of(rows)
  counts = {kind: sum(r["class"] == kind for r in rows) for kind in classes}
  slides = np.array([r["slide"] for r in rows])
  where = ", ".join(f"{k} ×{v:g}" if k in SCALE_FACTORS else f"{k} {v:g}"
                    for k, v in (world or {}).items()) or "the suite's world"
  reach = f"; reach: {reach_label}" if STAYS not in classes else ""
  lines = [f"### {row}: where the push leaves the object ({len(rows)} seeds, {where}{reach})",
           "", "| " + " | ".join(CLASS_TITLES[k] for k in classes)
           + " | slide, median / max [m] |", "|---|" + "---|" * len(classes),
           "| " + " | ".join(str(counts[k]) for k in classes)
           + f" | {np.median(slides):.3f} / {slides.max():.3f} |", ""]
  for name, table in tables.items():
    ends = sorted({end for per_class in table.values() for end in per_class},
                  key=lambda end: (end != "lifted", end))
    lifted = sum(table[kind].get("lifted", 0) for kind in classes)
    lines += [f"{name}: {lifted} of {len(rows)} lifted", "",
              "| class | trials | " + " | ".join(ends) + " |",
              "|---|---|" + "---|" * len(ends)]
    for kind in classes:
      lines.append(f"| {CLASS_TITLES[kind]} | {counts[kind]} | "
                   + " | ".join(str(table[kind].get(end, 0)) for end in ends) + " |")
    lines.append("")
  return "\n".join(lines)


def plot(rows, trials_by_policy, path):
  """The starts and ends on the workspace, a colour a class; a cross at
  the end of each seed an evaluated policy did not lift."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  from matplotlib.patches import Rectangle  # pylint: disable=import-outside-toplevel
  from graspsuite.tasks.initial_states import HOME_PALM_XY, OBJECT_WORKSPACE  # pylint: disable=import-outside-toplevel
  colours = {"left": "tab:red", "out_of_reach": "tab:orange", "in_reach": "tab:green",
             STAYS: "tab:green"}
  panels = max(1, len(trials_by_policy))
  figure, axes = plt.subplots(1, panels, figsize=(4.6 * panels, 5.8), squeeze=False)
  for axis, name in zip(axes[0], list(trials_by_policy) or [None]):
    (x0, x1), (y0, y1) = OBJECT_WORKSPACE
    axis.add_patch(Rectangle((y0, x0), y1 - y0, x1 - x0, fill=False, color="0.5",
                             linestyle="--", label="placements"))
    axis.add_patch(Rectangle((OBJECT_BOUNDS_Y[0], OBJECT_BOUNDS_X[0]),
                             OBJECT_BOUNDS_Y[1] - OBJECT_BOUNDS_Y[0],
                             OBJECT_BOUNDS_X[1] - OBJECT_BOUNDS_X[0], fill=False, color="0.2",
                             label="object bounds"))
    for kind in classes_of(rows):
      chosen = [r for r in rows if r["class"] == kind]
      for r in chosen:
        axis.plot([r["start_y"], r["end_y"]], [r["start_x"], r["end_x"]], color=colours[kind],
                  linewidth=0.5, alpha=0.5)
      if chosen:
        axis.scatter([r["end_y"] for r in chosen], [r["end_x"] for r in chosen], s=14,
                     color=colours[kind],
                     label=f"{CLASS_TITLES[kind]} ({len(chosen)})"
                     + (", where it left" if kind == "left" else ""))
    axis.scatter([HOME_PALM_XY[1]], [HOME_PALM_XY[0]], marker="s", s=30, color="tab:blue",
                 label="the palm at home")
    if name is not None:
      failed = [(r["end_y"], r["end_x"]) for r in rows
                if not trials_by_policy[name][r["seed"]]["lift"]]
      if failed:
        axis.scatter(*zip(*failed), marker="x", s=30, color="black",
                     label=f"{name}: no lift ({len(failed)})")
      axis.set_title(name, fontsize=9)
    axis.set_xlim(OBJECT_BOUNDS_Y[1] + 0.02, OBJECT_BOUNDS_Y[0] - 0.02)  # +y to the left
    axis.set_ylim(OBJECT_BOUNDS_X[0] - 0.02, OBJECT_BOUNDS_X[1] + 0.02)
    axis.set_aspect("equal")
    axis.set_xlabel("y [m]")
    axis.set_ylabel("x [m] (away from the robot)")
    axis.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=2)
  figure.tight_layout()
  figure.savefig(path, dpi=110)
  plt.close(figure)


def write_csv(rows, path):
  with open(path, "w", newline="", encoding="utf-8") as stream:
    writer = csv.DictWriter(stream, fieldnames=FIELDS)
    writer.writeheader()
    writer.writerows(rows)


def parse_evaluation(text):
  label, separator, path = text.partition("=")
  if not separator or not label or not path:
    raise argparse.ArgumentTypeError(f"an evaluation is LABEL=PATH, got {text!r}")
  return label, path


def parse_world(text):
  factor, separator, value = text.partition("=")
  if not separator or factor not in FACTORS:
    raise argparse.ArgumentTypeError(f"a world factor is FACTOR=VALUE with FACTOR one of "
                                     f"{', '.join(FACTORS)}, got {text!r}")
  try:
    return factor, float(value)
  except ValueError:
    raise argparse.ArgumentTypeError(f"{factor}'s value must be a number, got {value!r}") from None


def parse_args(argv=None):
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.push_reach",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("--row", default="dynamic_8n", choices=("dynamic_5n", "dynamic_8n"))
  parser.add_argument("--trials", type=int, default=100)
  parser.add_argument("--seed", type=int, default=1000)
  parser.add_argument("--checkpoint", default=None,
                      help="the policy whose reach decides the classes (default: the shipped one)")
  parser.add_argument("--evaluation", type=parse_evaluation, nargs="*", default=[],
                      help="LABEL=evaluation.json: a policy's evaluated trials of the row")
  parser.add_argument("--world", type=parse_world, nargs="*", default=[],
                      help="FACTOR=VALUE: randomisation factors fixed in both passes")
  parser.add_argument("--no-reach", action="store_true",
                      help="only the passive pushes: left or stays, and the slides")
  parser.add_argument("--mount", default="arm", choices=("arm", "floating"))
  parser.add_argument("--output", default="docs/push_reach")
  parser.add_argument("--no-progress", action="store_true")
  args = parser.parse_args(argv)
  if args.trials < 1:
    parser.error("--trials must be at least 1")
  for _, path in args.evaluation:
    if not pathlib.Path(path).is_file():
      parser.error(f"no evaluation file {path}")
  args.world = dict(args.world)
  return args


@reports_bad_input("python -m agents.experiments.push_reach")
def main(argv=None):
  args = parse_args(argv)
  from agents.evaluation.policies import make_policy  # pylint: disable=import-outside-toplevel
  output = pathlib.Path(args.output)
  output.mkdir(parents=True, exist_ok=True)
  seeds = list(range(args.seed, args.seed + args.trials))
  # The policy's trials first: a bad file fails before minutes of simulation.
  trials = {label: policy_trials(path, args.row) for label, path in args.evaluation}
  policy = None if args.no_reach else make_policy("trained", args.checkpoint)
  with stop_on_signals():
    rests = passive_rests(args.row, seeds, args.mount, args.world,
                          progress=not args.no_progress)
    lifted = None if policy is None else lifts_from_rest(
        policy, rests, args.mount, args.world, progress=not args.no_progress)
  rows = classify(rests, lifted)
  write_csv(rows, output / "push_reach.csv")
  tables = {label: cross_table(rows, found) for label, found in trials.items()}
  text = markdown(rows, args.row, args.checkpoint or "the shipped policy", tables, args.world)
  (output / "push_reach.md").write_text(text + "\n", encoding="utf-8")
  plot(rows, trials, output / "push_reach.png")
  print(text)
  print(f"wrote {output / 'push_reach.csv'}, push_reach.md and push_reach.png")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
