"""A controlled comparison: one training variant, several seeds, each trained and evaluated.

    python -m agents.experiments.sweep NAME [--seeds 0 1 2 3] [--frames 960000] [--config C]
        [--against OTHER] [key=value ...]

Seed ``S`` trains in ``ROOT/NAME/seed_S`` as ``python -m agents.train
seed=S collector.total_frames=FRAMES logging.output_dir=ROOT/NAME/seed_S
key=value ...`` would, then its deterministic policy is evaluated on
``--rows`` on each mount with trials asked for (``eval_arm``,
``eval_floating``: ``agents.evaluation.protocol`` folders). Prints, per mount, every
seed's success rates and their mean (``agents.experiments.compare``), beside the sweep
``OTHER`` (a name under the same root) when given, and writes them to
``NAME/comparison_MOUNT.md`` and ``.png``.

Run again with the same arguments, a killed sweep goes on where it stopped:
a run that reached its frames is not trained again, a shorter one resumes
from its checkpoint, an evaluation already written is kept. ``NAME/sweep.json``
records the settings; a sweep of that name with other settings is refused.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from agents.cli import reports_bad_input, stop_on_signals
from agents.experiments.compare import load_variant, markdown_table, plot

MOUNTS = ("arm", "floating")


def settings_of(args):
  """What makes two sweeps the same: everything but where and how verbosely."""
  return {"config": str(args.config), "overrides": list(args.overrides),
          "seeds": list(args.seeds), "frames": int(args.frames), "rows": list(args.rows),
          "trials": {"arm": int(args.arm_trials), "floating": int(args.floating_trials)}}


def claim(folder, settings):
  """Creates ``folder/sweep.json`` or checks that it records ``settings``."""
  folder.mkdir(parents=True, exist_ok=True)
  record = folder / "sweep.json"
  if record.exists():
    recorded = json.loads(record.read_text())
    if recorded != settings:
      changed = sorted(k for k in set(recorded) | set(settings)
                       if recorded.get(k) != settings.get(k))
      raise ValueError(f"the sweep {str(folder)!r} was run with other settings "
                       f"({', '.join(changed)} differ): give it another name")
  else:
    record.write_text(json.dumps(settings, indent=1) + "\n")


def _log(folder, message):
  with (folder / "sweep.log").open("a") as handle:
    handle.write(time.strftime("%Y-%m-%d %H:%M:%S ", time.gmtime()) + message + "\n")


def run_seed(folder, seed, args, progress):
  """Trains (or resumes, or skips) one seed's run and evaluates it; its folder."""
  from agents.training.config import load_config  # pylint: disable=import-outside-toplevel
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  from agents.training.loop import train  # pylint: disable=import-outside-toplevel
  run = folder / f"seed_{seed}"
  config = load_config(args.config, [f"seed={seed}", f"collector.total_frames={args.frames}",
                                     f"logging.output_dir={run}", *args.overrides])
  _log(folder, f"seed {seed}: training to {args.frames} frames")
  summary = train(config, resume=True, progress=progress)  # returns at once when done
  _log(folder, f"seed {seed}: trained ({summary['frames']} frames)")
  for mount, trials in (("arm", args.arm_trials), ("floating", args.floating_trials)):
    output = run / f"eval_{mount}"
    if trials <= 0 or (output / "evaluation.json").exists():
      continue
    evaluate("trained", str(run / "checkpoint.pt"), trials=trials, seed=0, workers=args.workers,
             rows=tuple(args.rows), task_kwargs={"mount": mount}, output=output, plot=False,
             progress=progress)
    _log(folder, f"seed {seed}: evaluated on the {mount} mount ({trials} trials a row)")
  return run


def comparison(root, name, against, rows, mount):
  """Variants (this sweep, and ``against``'s if given) evaluated on ``mount``."""
  variants = []
  for label in [name] + ([against] if against else []):
    folder = root / label
    evaluations = sorted(folder.glob(f"seed_*/eval_{mount}"))
    if not evaluations:
      raise FileNotFoundError(f"the sweep {str(folder)!r} has no evaluation on the {mount} "
                              "mount")
    variants.append(load_variant(label, evaluations, rows))
  return variants


@reports_bad_input("python -m agents.experiments.sweep")
def main(argv=None):
  """Trains and evaluates one variant over several seeds, then compares."""
  from agents.training.config import DEFAULT_CONFIG  # pylint: disable=import-outside-toplevel
  from graspsuite.tasks.scenarios import TABLE_I_ROWS  # pylint: disable=import-outside-toplevel
  parser = argparse.ArgumentParser(prog="python -m agents.experiments.sweep",
                                   description=__doc__.splitlines()[0])
  parser.add_argument("name", help="the variant's name: its folder under --root")
  parser.add_argument("overrides", nargs="*", help="config overrides of the variant (key=value)")
  parser.add_argument("--config", default=str(DEFAULT_CONFIG))
  parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
  parser.add_argument("--frames", type=int, default=960_000, help="frames of every run")
  parser.add_argument("--rows", nargs="+", default=["static", "dynamic_regrasp"],
                      choices=list(TABLE_I_ROWS))
  parser.add_argument("--arm-trials", type=int, default=20, help="0: no arm evaluation")
  parser.add_argument("--floating-trials", type=int, default=10, help="0: none floating")
  parser.add_argument("--workers", type=int, default=2, help="evaluation processes")
  parser.add_argument("--root", default="outputs/sweeps")
  parser.add_argument("--against", default=None, help="another sweep's name, to compare with")
  parser.add_argument("--no-progress", action="store_true")
  args = parser.parse_args(argv)
  if args.frames < 1:
    parser.error("--frames must be at least 1")
  if args.arm_trials <= 0 and args.floating_trials <= 0:
    parser.error("evaluate on at least one mount (--arm-trials or --floating-trials)")
  bad = [o for o in args.overrides if "=" not in o]
  if bad:
    parser.error(f"overrides are key=value, got {' '.join(bad)}")
  root = pathlib.Path(args.root)
  folder = root / args.name
  if args.against and not (root / args.against / "sweep.json").is_file():
    raise FileNotFoundError(f"no sweep {args.against!r} under {str(root)!r} to compare with")
  claim(folder, settings_of(args))
  with stop_on_signals():
    for seed in args.seeds:
      run_seed(folder, seed, args, progress=not args.no_progress)
  for mount, trials in (("arm", args.arm_trials), ("floating", args.floating_trials)):
    if trials <= 0:
      continue
    variants = comparison(root, args.name, args.against, args.rows, mount)
    table = f"{mount} mount\n\n" + markdown_table(variants, args.rows)
    (folder / f"comparison_{mount}.md").write_text(table + "\n")
    plot(variants, args.rows, folder / f"comparison_{mount}.png")
    print(table + "\n")
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
