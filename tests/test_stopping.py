"""Stopping and killing the long-running tools: signals, SIGKILL and resume, dead workers."""

import csv
import os
import pathlib
import signal
import subprocess
import sys
import time

import psutil
import pytest

from agents.train import main as train_main
from agents.training.checkpoint import load_checkpoint

ROOT = pathlib.Path(__file__).resolve().parents[1]
TINY_TRAIN = ["--no-progress", "collector.kind=lean", "collector.workers=2",
              "collector.envs_per_worker=1", "collector.frames_per_batch=200",
              "ppo.minibatch_size=100", "ppo.epochs=1", "logging.tensorboard=false",
              "logging.checkpoint_every=1", "env.task_kwargs.mount=floating"]


def _start(*args):
  env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
  return subprocess.Popen([sys.executable, "-m", *args], cwd=ROOT, env=env, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)


def _alive(pid):
  """True while ``pid`` runs (a zombie, ended but not yet reaped, does not)."""
  try:
    return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
  except psutil.NoSuchProcess:
    return False


def _children(pid, recursive=False):
  """Live child processes of ``pid`` (with theirs, ``recursive``)."""
  return [child.pid for child in psutil.Process(pid).children(recursive=recursive)
          if _alive(child.pid)]


def _wait_for(condition, timeout, what):
  deadline = time.monotonic() + timeout
  while time.monotonic() < deadline:
    if condition():
      return
    time.sleep(0.2)
  raise AssertionError(f"timed out waiting for {what}")


def _tree(pid):
  """``pid`` and its descendants as (pid, status, command) for a failure message."""
  found = []
  for process in [psutil.Process(pid)] + psutil.Process(pid).children(recursive=True):
    try:
      found.append((process.pid, process.status(), " ".join(process.cmdline())[-60:]))
    except psutil.NoSuchProcess:
      pass
  return found


def _checkpointed_iteration(path):
  try:
    return load_checkpoint(path)["iteration"]
  except Exception:  # pylint: disable=broad-except  (not written yet, or being replaced)
    return 0


def _workers(pid):
  """Live multiprocessing workers of ``pid``: its spawned children (TorchRL's
  collectors) and the children of its fork server (the suite's own workers)."""
  found = []
  for child in _children(pid):
    try:
      cmdline = " ".join(psutil.Process(child).cmdline())
    except psutil.NoSuchProcess:
      continue
    if "spawn_main" in cmdline:
      found.append(child)
    elif "forkserver" in cmdline:
      found.extend(_children(child))
  return found


def _wait_for_workers(process, count, timeout=90):
  _wait_for(lambda: len(_workers(process.pid)) >= count, timeout, f"{count} workers")
  return _workers(process.pid)


# The multisync case is long (36 s): TorchRL's collector, not the default.
@pytest.mark.parametrize("kind", [pytest.param("multisync", marks=pytest.mark.long), "lean"])
def test_sigterm_stops_training_and_its_workers_with_the_checkpoint_intact(tmp_path, kind):
  process = _start("agents.train", *TINY_TRAIN, "collector.total_frames=1000000",
                   f"collector.kind={kind}",
                   f"logging.output_dir={tmp_path}")
  try:
    _wait_for(lambda: _checkpointed_iteration(tmp_path / "checkpoint.pt") >= 1, 120,
              "a first checkpoint")
    workers = _children(process.pid, recursive=True)  # the fork server's workers too
    assert len(_workers(process.pid)) == 2, workers
    sent = time.monotonic()
    process.send_signal(signal.SIGTERM)
    try:
      _, stderr = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
      raise AssertionError(f"still running 30 s after SIGTERM: {_tree(process.pid)}") from None
    assert time.monotonic() - sent < 15
  finally:
    if process.poll() is None:
      os.killpg(process.pid, signal.SIGKILL)
  assert process.returncode == 128 + signal.SIGTERM, stderr
  assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr
  _wait_for(lambda: not any(_alive(w) for w in workers), 10, "the workers to end")
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
  assert state["iteration"] >= 1 and int(rows[-1]["iteration"]) >= state["iteration"]


def _kill_a_worker(process, timeout, after=lambda: None):
  """SIGKILLs one of ``process``'s two workers once ``after()`` returned; its
  stderr once it ended (within ``timeout``), and the workers' pids."""
  try:
    workers = _wait_for_workers(process, 2)
    after()
    os.kill(workers[0], signal.SIGKILL)
    _, stderr = process.communicate(timeout=timeout)
  finally:
    if process.poll() is None:
      os.killpg(process.pid, signal.SIGKILL)
  return stderr, workers


def test_a_killed_collector_worker_ends_the_run_with_the_checkpoint_intact(tmp_path):
  process = _start("agents.train", *TINY_TRAIN, "collector.kind=lean",
                   "collector.total_frames=1000000", f"logging.output_dir={tmp_path}")
  stderr, workers = _kill_a_worker(process, 60, lambda: _wait_for(
      lambda: _checkpointed_iteration(tmp_path / "checkpoint.pt") >= 1, 120,
      "a first checkpoint"))
  assert process.returncode == 1, stderr
  assert "error: a collector worker died" in stderr and "--resume" in stderr
  assert "Traceback" not in stderr
  _wait_for(lambda: not any(_alive(w) for w in workers), 15, "the other worker to end")
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
  assert state["iteration"] >= 1 and int(rows[-1]["iteration"]) == state["iteration"]


def test_sigkill_mid_run_then_resume_logs_every_iteration_once(tmp_path):
  process = _start("agents.train", *TINY_TRAIN, "collector.total_frames=1000000",
                   f"logging.output_dir={tmp_path}")
  try:
    _wait_for(lambda: _checkpointed_iteration(tmp_path / "checkpoint.pt") >= 1, 120,
              "a checkpointed iteration")
  finally:
    os.killpg(process.pid, signal.SIGKILL)  # the whole run, workers included, at once
    process.communicate(timeout=30)
  killed_at = load_checkpoint(tmp_path / "checkpoint.pt")["frames"]
  total = killed_at + 2 * 200
  # The resume as python -m agents.train runs it, in this process.
  assert train_main(["--resume", *TINY_TRAIN, f"collector.total_frames={total}",
                     f"logging.output_dir={tmp_path}"]) == 0
  rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
  iterations = [int(r["iteration"]) for r in rows]
  frames = [int(r["frames"]) for r in rows]
  assert iterations == list(range(1, len(rows) + 1))
  assert all(b > a for a, b in zip(frames, frames[1:])) and frames[-1] == total
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  assert state["frames"] == total and state["iteration"] == iterations[-1]


def test_a_killed_evaluation_worker_is_reported_and_no_table_is_written(tmp_path):
  process = _start("agents.evaluate", "--policy", "scripted", "--trials", "4", "--rows",
                   "static", "--workers", "2", "--no-plot", "--output", str(tmp_path))
  stderr, _ = _kill_a_worker(process, 120, lambda: time.sleep(1.0))
  assert process.returncode == 1, stderr
  last = stderr.strip().splitlines()[-1]
  assert "an evaluation worker died" in last and "static seed" in last, stderr
  assert not (tmp_path / "evaluation.md").exists()
  assert not (tmp_path / "evaluation.json").exists()


def test_ctrl_c_stops_an_evaluation_and_its_workers(tmp_path):
  # SIGINT, which the pool's workers ignore; SIGTERM goes through the same
  # handler (agents.cli.stop_on_signals), tested on training above.
  signum = signal.SIGINT
  process = _start("agents.evaluate", "--policy", "scripted", "--trials", "20", "--rows",
                   "static", "--workers", "2", "--no-plot", "--output", str(tmp_path))
  try:
    _wait_for_workers(process, 2)
    workers = _children(process.pid, recursive=True)
    time.sleep(1.0)
    sent = time.monotonic()
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=30)
    assert time.monotonic() - sent < 10
  finally:
    if process.poll() is None:
      os.killpg(process.pid, signal.SIGKILL)
  assert process.returncode == 128 + signum, stderr
  assert "Traceback" not in stderr and "leaked semaphore" not in stderr, stderr
  _wait_for(lambda: not any(_alive(w) for w in workers), 10, "the workers to end")
  assert not (tmp_path / "evaluation.md").exists()


def test_a_finished_evaluation_leaves_no_leaked_semaphores(tmp_path):
  process = _start("agents.evaluate", "--policy", "scripted", "--trials", "1", "--rows",
                   "static", "--workers", "2", "--no-plot", "--output", str(tmp_path))
  _, stderr = process.communicate(timeout=180)
  assert process.returncode == 0, stderr
  assert "leaked" not in stderr and "Traceback" not in stderr, stderr
  assert (tmp_path / "evaluation.md").exists()
