"""``python -m agents.view``: the command of :mod:`agents.evaluation.view`."""

from agents.evaluation.view import main

if __name__ == "__main__":
  raise SystemExit(main())
