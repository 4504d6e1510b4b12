"""Bad input to the command-line tools: one line on stderr, exit status 2, no traceback."""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(*args, timeout=120):
  env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
  return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=env, capture_output=True,
                        text=True, timeout=timeout, check=False)


@pytest.fixture(scope="module")
def garbage_checkpoint(tmp_path_factory):
  path = tmp_path_factory.mktemp("cli") / "garbage.pt"
  path.write_bytes(b"not a checkpoint at all")
  return path


@pytest.mark.parametrize("args, message", [
    (("agents.train", "ppo.learning_rate=1"), "bad override"),
    (("agents.train", "ppo.lr=fast"), "ppo.lr takes a number"),
    (("agents.train", "--config", "no/such.yaml"), "no config at"),
    (("agents.evaluate", "--checkpoint", "no/such.pt", "--trials", "1"), "no checkpoint at"),
    (("agents.evaluate", "--policy", "scripted", "--trials", "0"), "--trials must be at least 1"),
    (("agents.render", "--task", "juggle"), "invalid choice: 'juggle'"),
    (("agents.render", "--policy", "scripted", "--prop", "banana", "--output",
      "/tmp/graspsuite_cli_test/x.mp4"), "unknown prop 'banana'"),
    (("agents.training_log", "no/such/run"), "no/such/run"),
    (("agents.demo", "--trials", "0"), "--trials must be at least 1"),
    (("agents.demo", "--policy", "scripted", "--mount", "wall"), "invalid choice: 'wall'"),
    (("agents.demo", "--checkpoint", "no/such.pt", "--no-video"), "no checkpoint at"),
])
def test_bad_input_ends_with_one_line_and_status_2(args, message):
  result = _run(*args)
  assert result.returncode == 2, result.stderr
  assert "Traceback" not in result.stderr
  last = result.stderr.strip().splitlines()[-1]
  assert message in last, result.stderr


def test_a_garbage_checkpoint_is_named_before_any_worker_starts(garbage_checkpoint):
  result = _run("agents.evaluate", "--checkpoint", str(garbage_checkpoint), "--trials", "1",
                "--workers", "2", timeout=60)
  assert result.returncode == 2
  assert f"not a graspsuite checkpoint ({garbage_checkpoint})" in result.stderr
  assert "Traceback" not in result.stderr


def test_an_output_folder_that_cannot_be_written_is_named(tmp_path):
  blocker = tmp_path / "a_file"
  blocker.write_text("")
  result = _run("agents.evaluate", "--policy", "scripted", "--trials", "1",
                "--output", str(blocker / "sub"))
  assert result.returncode == 2
  assert "cannot write to the output folder" in result.stderr.strip().splitlines()[-1]
