"""Bad input to the command-line tools: one line on stderr, exit status 2, no traceback.

Each tool's ``main`` is called in this process (what ``python -m TOOL`` runs,
without a fresh interpreter's seconds of imports); one case goes through
``python -m`` itself to show that nothing else reaches stderr there.
"""

import importlib
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _main(capsys, module, *args):
  """(exit status, stderr) of ``python -m module args``, run in this process."""
  capsys.readouterr()
  try:
    status = importlib.import_module(module).main(list(args))
  except SystemExit as stop:  # argparse's own errors
    status = stop.code
  return status, capsys.readouterr().err


@pytest.fixture(scope="module")
def garbage_checkpoint(tmp_path_factory):
  path = tmp_path_factory.mktemp("cli") / "garbage.pt"
  path.write_bytes(b"not a checkpoint at all")
  return path


@pytest.fixture(scope="module")
def broken_yaml(tmp_path_factory):
  path = tmp_path_factory.mktemp("cli") / "broken.yaml"
  path.write_text("ppo:\n  lr: 1.0e-4\n  epochs: [1, 2\nenv:\n  task: train\n")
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
    (("agents.training.log", "no/such/run"), "no/such/run"),
    (("agents.demo", "--trials", "0"), "--trials must be at least 1"),
    (("agents.demo", "--policy", "scripted", "--mount", "wall"), "invalid choice: 'wall'"),
    (("agents.demo", "--checkpoint", "no/such.pt", "--no-video"), "no checkpoint at"),
])
def test_bad_input_ends_with_one_line_and_status_2(capsys, args, message):
  status, stderr = _main(capsys, *args)
  assert status == 2, stderr
  assert "Traceback" not in stderr
  last = stderr.strip().splitlines()[-1]
  assert message in last, stderr


def test_a_yaml_syntax_error_names_the_file_and_the_line(capsys, broken_yaml, tmp_path):
  status, stderr = _main(capsys, "agents.train", "--config", str(broken_yaml))
  assert status == 2
  lines = stderr.strip().splitlines()
  assert len(lines) == 1, stderr
  assert lines[0].startswith(f"python -m agents.train: error: {broken_yaml}: not valid YAML, line 4")
  listed = tmp_path / "list.yaml"
  listed.write_text("- ppo\n- env\n")
  status, stderr = _main(capsys, "agents.train", "--config", str(listed))
  assert status == 2 and "a config is a YAML mapping" in stderr.strip().splitlines()[-1]


def test_python_m_prints_the_one_line_and_nothing_else(broken_yaml):
  env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), PYTHONWARNINGS="ignore")
  result = subprocess.run([sys.executable, "-m", "agents.train", "--config", str(broken_yaml)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
                          check=False)
  assert result.returncode == 2, result.stderr
  assert result.stderr.strip().splitlines() == [
      f"python -m agents.train: error: {broken_yaml}: not valid YAML, "
      "line 4, column 4: did not find expected ',' or ']'"], result.stderr


def test_a_garbage_checkpoint_is_named_before_any_worker_starts(capsys, garbage_checkpoint):
  status, stderr = _main(capsys, "agents.evaluate", "--checkpoint", str(garbage_checkpoint),
                         "--trials", "1", "--workers", "2")
  assert status == 2
  assert f"not a graspsuite checkpoint ({garbage_checkpoint})" in stderr
  assert "Traceback" not in stderr


def test_an_override_the_curriculum_outvotes_is_warned_of_before_training(capsys, tmp_path):
  # The missing checkpoint stops the run before any worker starts.
  status, stderr = _main(capsys, "agents.train", "env.props=[can]", "init_from=no/such.pt",
                         f"logging.output_dir={tmp_path}")
  warning, error = stderr.strip().splitlines()
  assert warning.startswith("python -m agents.train: warning: env.props is also set by the "
                            "curriculum's stages contact, floating")
  assert status == 2 and "no checkpoint at" in error


def test_an_output_folder_that_cannot_be_written_is_named(capsys, tmp_path):
  blocker = tmp_path / "a_file"
  blocker.write_text("")
  status, stderr = _main(capsys, "agents.evaluate", "--policy", "scripted", "--trials", "1",
                         "--output", str(blocker / "sub"))
  assert status == 2
  assert "cannot write to the output folder" in stderr.strip().splitlines()[-1]
