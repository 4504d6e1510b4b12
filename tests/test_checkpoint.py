"""Checkpoints are read without running code, and bad files say what they are."""

import os
import pickle

import pytest
import torch

from agents.evaluation.policies import SHIPPED_CHECKPOINT, TrainedPolicy
from agents.training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint


class _CreatesAFile:
  """Unpickling this would create a file (a stand-in for arbitrary code)."""

  def __init__(self, path):
    self.path = path

  def __reduce__(self):
    return (os.mkdir, (self.path,))


def test_a_pickle_that_runs_code_is_refused_and_its_code_does_not_run(tmp_path):
  marker = tmp_path / "created_by_unpickling"
  crafted = tmp_path / "crafted.pt"
  torch.save({"actor": {}, "config": {}, "iteration": 0, "frames": 0,
              "payload": _CreatesAFile(str(marker))}, crafted)
  assert not marker.exists()
  with pytest.raises(CheckpointError, match="not a graspsuite checkpoint.*refused unopened"):
    load_checkpoint(crafted)
  assert not marker.exists()
  # The same file opened the unsafe way does run it: the test can fail.
  torch.load(crafted, weights_only=False)
  assert marker.exists()


@pytest.mark.parametrize("content", [b"", b"garbage" * 10, pickle.dumps([1, 2, 3])])
def test_truncated_or_garbage_files_name_the_path(tmp_path, content):
  path = tmp_path / "bad.pt"
  path.write_bytes(content)
  with pytest.raises(CheckpointError, match=f"not a graspsuite checkpoint \\({path}\\)"):
    load_checkpoint(path)


def test_a_truncated_real_checkpoint_and_one_missing_keys_are_refused(tmp_path):
  whole = SHIPPED_CHECKPOINT.read_bytes()
  (tmp_path / "cut.pt").write_bytes(whole[: len(whole) // 2])
  with pytest.raises(CheckpointError, match="cut.pt"):
    load_checkpoint(tmp_path / "cut.pt")
  save_checkpoint(tmp_path / "partial.pt", {"actor": {}})
  with pytest.raises(CheckpointError, match="expected the keys actor, config, iteration, frames"):
    load_checkpoint(tmp_path / "partial.pt")


def test_the_shipped_checkpoint_loads_with_tensors_only():
  state = load_checkpoint(SHIPPED_CHECKPOINT)
  assert isinstance(state["config"], dict) and state["frames"] > 0
  assert TrainedPolicy(SHIPPED_CHECKPOINT).frames == state["frames"]


def test_an_actor_that_does_not_fit_its_config_says_what_differs(tmp_path):
  state = load_checkpoint(SHIPPED_CHECKPOINT)
  state["config"]["network"]["hidden"] = [32, 32]
  save_checkpoint(tmp_path / "mismatch.pt", state)
  with pytest.raises(CheckpointError, match=r"does not fit the network its config names \(hidden \[32, 32\]\)"):
    TrainedPolicy(tmp_path / "mismatch.pt")
  save_checkpoint(tmp_path / "foreign.pt", {"actor": {"w": torch.zeros(2)}, "config": {},
                                            "iteration": 0, "frames": 0})
  with pytest.raises(CheckpointError, match="no PPO actor"):
    TrainedPolicy(tmp_path / "foreign.pt")
