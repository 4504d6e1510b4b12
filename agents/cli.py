"""What the command-line tools share: bad input ends in one line and exit status 2.

Every tool's ``main`` is wrapped by :func:`reports_bad_input`: an error that
says the input was wrong (an unknown task or config key, a value of the wrong
type, a missing, unreadable or foreign checkpoint, an output folder that
cannot be written) is printed as ``PROG: error: MESSAGE`` on stderr, with no
traceback, and the tool exits 2, as argparse does for its own errors.
SIGTERM (what a cluster scheduler sends) and SIGINT stop a tool through
:func:`stop_on_signals`: its workers are shut down and it exits 128 + the
signal number.
"""

from __future__ import annotations

import contextlib
import functools
import pathlib
import signal
import sys

from agents.training.checkpoint import CheckpointError

# Raised by the project for bad input (ValueError covers unknown names and
# values, CheckpointError is one); OSError covers missing and unwritable paths.
BAD_INPUT_ERRORS = (CheckpointError, ValueError, OSError)
BAD_INPUT_STATUS = 2


def reports_bad_input(prog):
  """Decorator for a ``main(argv=None) -> int`` of the tool ``prog``."""
  def wrap(main):
    @functools.wraps(main)
    def guarded(argv=None):
      try:
        return main(argv)
      except Stopped as stop:
        print(f"{prog}: stopped by {stop}", file=sys.stderr)
        return 128 + stop.signum
      except BAD_INPUT_ERRORS as error:
        message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        print(f"{prog}: error: {message}", file=sys.stderr)
        return BAD_INPUT_STATUS
    return guarded
  return wrap


def writable_folder(path):
  """``path`` as a folder that exists (created) and can be written, else OSError."""
  folder = pathlib.Path(path)
  try:
    folder.mkdir(parents=True, exist_ok=True)
    probe = folder / ".write_test"
    probe.write_bytes(b"")
    probe.unlink()
  except OSError as error:
    raise OSError(f"cannot write to the output folder {str(folder)!r} ({error.strerror or error})"
                  ) from None
  return folder


class Stopped(KeyboardInterrupt):
  """SIGTERM or SIGINT arrived: stop at the next safe point (a KeyboardInterrupt,
  so that ``finally`` blocks and context managers shut workers down)."""

  def __init__(self, signum):
    super().__init__(signal.Signals(signum).name)
    self.signum = signum


@contextlib.contextmanager
def stop_on_signals(signals=(signal.SIGTERM, signal.SIGINT)):
  """Within the block, SIGTERM and SIGINT raise :class:`Stopped` in the main thread
  (SIGTERM's default would kill the process without shutting its workers down)."""
  def handler(signum, frame):
    del frame  # Unused.
    raise Stopped(signum)
  previous = {s: signal.signal(s, handler) for s in signals}
  try:
    yield
  finally:
    for s, old in previous.items():
      signal.signal(s, old)


def ignore_stop_signals():
  """For worker processes: the parent handles SIGINT and SIGTERM and shuts them down."""
  signal.signal(signal.SIGINT, signal.SIG_IGN)
