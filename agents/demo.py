"""``python -m agents.demo``: the command of :mod:`agents.evaluation.demo`."""

from agents.evaluation.demo import main

if __name__ == "__main__":
  raise SystemExit(main())
