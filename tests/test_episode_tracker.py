"""The episodes a training batch ends: returns, lengths and reward terms across batches."""

import torch
from tensordict import TensorDict

from agents.training.episode_tracker import COLUMNS, EpisodeTracker
from graspsuite.tasks.rewards import TERM_NAMES


def _batch(generator, workers=2, worlds=3, steps=40, end_rate=0.06):
  shape = (workers, worlds, steps)
  return TensorDict({"next": {
      "reward": torch.randn(*shape, 1, generator=generator) * 50.0,
      "reward_terms": torch.randn(*shape, len(TERM_NAMES), generator=generator),
      "done": torch.rand(*shape, 1, generator=generator) < end_rate,
      "stable_grasp": (torch.rand(*shape, 1, generator=generator) < 0.5).float(),
      "physics_error": (torch.rand(*shape, 1, generator=generator) < 0.1).float(),
  }}, batch_size=shape)


class _TorchLoop:
  """The tracker as a loop of torch operations over the batch's steps."""

  def __init__(self):
    self.sums = None

  def update(self, data):
    nxt = data["next"]
    steps = nxt["reward"].shape[-2]
    reward, terms, done, stable, physics = (
        nxt[key].reshape(-1, steps, nxt[key].shape[-1])
        for key in ("reward", "reward_terms", "done", "stable_grasp", "physics_error"))
    if self.sums is None:
      self.sums = torch.zeros(reward.shape[0], 2 + len(TERM_NAMES))
    finished = []
    for t in range(steps):
      self.sums[:, 0] += reward[:, t, 0]
      self.sums[:, 1] += 1
      self.sums[:, 2:] += terms[:, t]
      for e in torch.nonzero(done[:, t, 0]).flatten().tolist():
        finished.append(torch.cat([self.sums[e], physics[e, t], stable[e, t]]))
        self.sums[e] = 0
    return torch.stack(finished) if finished else None


def test_its_rows_are_the_torch_loops_bit_for_bit_across_batches():
  generator = torch.Generator().manual_seed(0)
  tracker, reference = EpisodeTracker(), _TorchLoop()
  rows, longest = 0, 0.0
  for _ in range(4):  # episodes run on from batch to batch
    data = _batch(generator)
    got, want = tracker.update(data), reference.update(data)
    assert got.shape == want.shape and got.shape[1] == len(COLUMNS)
    assert torch.equal(got, want)
    rows += got.shape[0]
    longest = max(longest, got[:, 1].max().item())
  assert rows > 10
  assert longest > 40  # an episode counted over two batches


def test_a_batch_where_no_episode_ends_gives_none_and_keeps_the_sums():
  generator = torch.Generator().manual_seed(1)
  tracker = EpisodeTracker()
  quiet = _batch(generator, end_rate=0.0)
  assert tracker.update(quiet) is None
  ending = _batch(generator, steps=5, end_rate=0.0)
  ending["next", "done"][..., -1, :] = True  # every world ends at the last step
  rows = tracker.update(ending)
  assert rows.shape[0] == 6 and torch.all(rows[:, 1] == 45)
  reward = torch.cat([quiet["next", "reward"], ending["next", "reward"]], dim=2)
  torch.testing.assert_close(rows[:, 0], reward.reshape(6, 45).sum(1), rtol=1e-5, atol=1e-3)


def test_progress_csv_reads_each_column_by_its_name():
  from agents.training.loop import _progress_row  # pylint: disable=import-outside-toplevel
  # Two episodes with a distinct value in every column, so that a column
  # read from the wrong place shows.
  values = {name: [10.0 * (k + 1), 10.0 * (k + 1) + 2.0] for k, name in enumerate(COLUMNS)}
  values["physics_error"], values["stable_grasp"] = [1.0, 0.0], [1.0, 1.0]
  finished = torch.tensor([[values[name][e] for name in COLUMNS] for e in range(2)])
  row = _progress_row(7, 28000, 4000, 0.3, 0.1, [[0.5, 2.0, 0.0]], finished)
  assert row["episodes"] == 2 and row["physics_errors"] == 1 and row["success_rate"] == 1.0
  assert row["episode_return"] == 11.0 and row["episode_length"] == 21.0
  for name in TERM_NAMES:
    assert row[f"term_{name}"] == values[name][0] + 1.0
  assert row["fps"] == 10000.0 and row["loss_critic"] == 2.0
