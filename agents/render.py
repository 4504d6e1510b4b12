"""``python -m agents.render``: the command of :mod:`agents.evaluation.render`."""

from agents.evaluation.render import main

if __name__ == "__main__":
  raise SystemExit(main())
