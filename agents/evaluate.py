"""``python -m agents.evaluate``: the command of :mod:`agents.evaluation.protocol`."""

from agents.evaluation.protocol import main

if __name__ == "__main__":
  raise SystemExit(main())
