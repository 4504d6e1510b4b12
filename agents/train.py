"""Train the paper's PPO policy from a YAML config.

    python -m agents.train [--config agents/configs/ppo_grasp.yaml] [--resume] [key=value ...]

Writes progress.csv, TensorBoard logs, checkpoint.pt and learning_curve.png to
the config's logging.output_dir. ``--resume`` continues a killed run there.
SIGTERM or SIGINT stops it within seconds, collector workers included, with
the last checkpoint intact (exit status 143 or 130).
"""

from __future__ import annotations

import argparse
import json
import sys

from agents.cli import reports_bad_input, stop_on_signals
from agents.training.config import DEFAULT_CONFIG, load_config
from agents.training.curriculum import shadowed
from agents.training.lean_collector import CollectorError
from agents.training.loop import train


@reports_bad_input("python -m agents.train")
def main(argv=None):
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--config", default=str(DEFAULT_CONFIG))
  parser.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
  parser.add_argument("--no-progress", action="store_true")
  parser.add_argument("overrides", nargs="*", help="dotted overrides, e.g. ppo.lr=1e-4")
  args = parser.parse_args(argv)
  config = load_config(args.config, args.overrides)
  for message in shadowed(config, args.overrides):  # an override the curriculum outvotes
    print(f"python -m agents.train: warning: {message}", file=sys.stderr)
  try:
    with stop_on_signals():  # SIGTERM/SIGINT: workers shut down, checkpoint kept, exit 143/130
      summary = train(config, resume=args.resume, progress=not args.no_progress)
  except CollectorError as error:  # the checkpoint of the last whole iteration stands
    print(f"python -m agents.train: error: {str(error).splitlines()[0]}; the last checkpoint "
          f"stands, --resume goes on from it", file=sys.stderr)
    detail = str(error).splitlines()[1:]  # a failed worker's traceback
    if detail:
      print("\n".join(detail), file=sys.stderr)
    return 1
  print(json.dumps(summary))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
