"""LeanCollector: MultiSyncCollector's batches bit for bit (the torch draw), the
compiled draw close to them, and runs trained with it."""

import copy
import pathlib
import subprocess
import sys

import pytest
import torch

pytest.importorskip("torchrl")

from torchrl.collectors import MultiSyncCollector  # pylint: disable=wrong-import-position
from torchrl.weight_update import SharedMemWeightSyncScheme  # pylint: disable=wrong-import-position

from agents.training.agent import make_agent  # pylint: disable=wrong-import-position
from agents.training.checkpoint import load_checkpoint  # pylint: disable=wrong-import-position
from agents.training.config import load_config  # pylint: disable=wrong-import-position
from agents.training.lean_collector import LeanCollector  # pylint: disable=wrong-import-position
from agents.training.loop import train  # pylint: disable=wrong-import-position
from agents.training.sampling_policy import SamplingPolicy  # pylint: disable=wrong-import-position
from agents.training.torchrl_env import make_grasp_env  # pylint: disable=wrong-import-position
from agents.training.worker_processes import WORKER_MODULES  # pylint: disable=wrong-import-position
from tests.test_ppo import TINY  # pylint: disable=wrong-import-position

WORKERS, WORLDS, STEPS, BATCHES = 2, 2, 30, 4


def _worker_kwargs(task, seed=11):
  # dynamic_8n, seed 3: the pushes at t = 0 carry cubes out of the workspace
  # in three episodes within the first 90 steps, so the batches hold
  # terminations (seed 11 has none since the cube is 0.926 kg); the 400-step
  # limit is not reached.
  return [dict(task=task, task_kwargs={"mount": "floating"}, num_envs=WORLDS, backend="batched",
               physics_threads=1, seed=seed + WORLDS * i, torch_seed=seed + i)
          for i in range(WORKERS)]


def _batches(collector, actor):
  """Every batch, with the actor's weights changed (and synced) after each."""
  batches = []
  for k, batch in enumerate(collector):
    batches.append(batch.clone())
    with torch.no_grad():
      for parameter in actor.parameters():
        parameter.mul_(1.0 + 0.05 * (k + 1))
    collector.update_policy_weights_()
  collector.shutdown()
  return batches


def test_the_batches_are_multisync_collectors_bit_for_bit():
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  initial = copy.deepcopy(actor.state_dict())
  kwargs, frames = _worker_kwargs("dynamic_8n", seed=3), WORKERS * WORLDS * STEPS
  reference = _batches(MultiSyncCollector(
      [make_grasp_env] * WORKERS, SamplingPolicy(actor), num_workers=WORKERS,
      create_env_kwargs=kwargs, cat_results="stack", frames_per_batch=frames,
      total_frames=frames * BATCHES, auto_register_policy_transforms=False,
      weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)}), actor)
  actor.load_state_dict(initial)
  lean = _batches(LeanCollector(kwargs, SamplingPolicy(actor), frames, frames * BATCHES,
                                draw="torch"), actor)
  assert len(lean) == len(reference) == BATCHES
  keys = set(reference[0].keys(True, True)) - {("collector", "traj_ids")}
  assert set(lean[0].keys(True, True)) == keys
  ended = torch.cat([b["next", "terminated"] for b in lean], dim=2)  # [workers, worlds, time, 1]
  assert 0 < ended[:, :, :-STEPS].sum() and ended.sum() < ended.numel() // 10  # ended, then reset
  assert not torch.equal(lean[0]["action"], lean[1]["action"])
  for k, (expected, got) in enumerate(zip(reference, lean)):
    assert got.batch_size == expected.batch_size == (WORKERS, WORLDS, STEPS)
    for key in keys:
      assert torch.equal(got[key], expected[key]), (k, key)


def test_the_compiled_draw_collects_the_torch_draws_batch_within_round_off():
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  kwargs, frames = _worker_kwargs("static")[:1], WORLDS * STEPS  # a draw is a worker's own
  batches = {}
  for draw in ("torch", "compiled"):
    collector = LeanCollector(kwargs, SamplingPolicy(actor), frames, frames, draw=draw)
    batches[draw] = next(iter(collector))
    collector.shutdown()
  exact, compiled = batches["torch"], batches["compiled"]
  # The same noise and numbers within float32 round-off; over 30 calm steps
  # the physics keeps the difference small.
  assert torch.equal(compiled["observation"][:, :, 0], exact["observation"][:, :, 0])
  for key in ("loc", "scale", "action", "action_log_prob", ("next", "observation")):
    difference = (compiled[key] - exact[key]).abs().max().item()
    assert difference < 1e-3, (key, difference)
  assert not torch.equal(compiled["action"], exact["action"])  # not the same code
  # What PPO's first epoch needs: the recorded log-probabilities are the
  # actor's own on the recorded draws (their pre-tanh values, as sampled).
  assert (compiled["action_log_prob"] - exact["action_log_prob"]).abs().max() < 1e-4


def test_bad_shapes_and_failing_workers_are_reported():
  policy = SamplingPolicy(make_agent(load_config())[0])
  kwargs = _worker_kwargs("static")
  with pytest.raises(ValueError, match="multiple of workers x worlds"):
    LeanCollector(kwargs, policy, frames_per_batch=30, total_frames=30)
  with pytest.raises(ValueError, match="as many worlds"):
    LeanCollector([kwargs[0], dict(kwargs[1], num_envs=3)], policy, 40, 40)
  with pytest.raises(ValueError, match="unknown draw 'numpy'"):
    LeanCollector(kwargs, policy, 40, 40, draw="numpy")
  broken = [dict(kwargs[0], task_kwargs={"mount": "nowhere"})]
  with pytest.raises(RuntimeError, match="a collector worker failed"):
    LeanCollector(broken, policy, 20, 20)


def _trained_actor(tmp_path, kind, *extra):
  out = tmp_path / "_".join((kind,) + extra)
  overrides = [o for o in TINY if not o.startswith("collector.kind")]
  train(load_config(overrides=overrides + [
      f"collector.kind={kind}", "collector.workers=2", "collector.envs_per_worker=1",
      "collector.total_frames=400", f"logging.output_dir={out}", *extra]), progress=False)
  return load_checkpoint(out / "checkpoint.pt")["actor"]


# Long (40 s): the batches above are multisync's across weight updates, and
# both collectors feed the same update.
@pytest.mark.long
def test_training_with_it_gives_multisyncs_weights(tmp_path):
  multisync = _trained_actor(tmp_path, "multisync")
  lean = _trained_actor(tmp_path, "lean", "collector.draw=torch")
  assert multisync.keys() == lean.keys()
  for key in multisync:
    torch.testing.assert_close(lean[key], multisync[key], rtol=0, atol=0, msg=key)


def test_a_worker_killed_between_batches_stops_the_collector_with_the_reason():
  # However the dead worker's pipe fails (a refused send, a reset or a closed
  # read), the learner hears that a worker died.
  import os  # pylint: disable=import-outside-toplevel
  import signal  # pylint: disable=import-outside-toplevel
  from agents.training.lean_collector import CollectorError  # pylint: disable=import-outside-toplevel
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  frames = WORKERS * WORLDS * STEPS
  collector = LeanCollector(_worker_kwargs("static"), SamplingPolicy(actor), frames, frames * 3)
  batches = iter(collector)
  try:
    next(batches)
    process = collector._processes[0]  # pylint: disable=protected-access
    os.kill(process.pid, signal.SIGKILL)
    process.join(timeout=10)
    with pytest.raises(CollectorError, match="a collector worker died"):
      next(batches)
  finally:
    collector.shutdown()


def test_timed_batches_are_the_same_and_their_parts_add_up(tmp_path):
  # Timing each worker's batch by part (logging.part_seconds) changes no number,
  # and a training run writes the parts of each worker and iteration.
  torch.manual_seed(0)
  actor = make_agent(load_config())[0]
  kwargs, frames = _worker_kwargs("dynamic_8n", seed=3), WORKERS * WORLDS * STEPS
  batches, parts = {}, None
  for timed in (False, True):
    collector = LeanCollector(kwargs, SamplingPolicy(actor), frames, frames, draw="torch",
                              time_parts=timed)
    batches[timed] = next(iter(collector))
    parts = collector.part_seconds
    collector.shutdown()
  for key in batches[False].keys(True, True):
    assert torch.equal(batches[True][key], batches[False][key]), key
  assert len(parts) == WORKERS
  for worker in parts:
    inner = sum(worker.get(k, 0.0) for k in ("draw", "reset", "before-step half", "physics",
                                             "measurements", "after-step half",
                                             "policy observation"))
    assert 0 < worker["physics"] < inner <= worker["batch"]
  from agents.training.log import read_progress  # pylint: disable=import-outside-toplevel
  out = tmp_path / "run"
  train(load_config(overrides=[*TINY, "collector.kind=lean", "collector.total_frames=400",
                               f"logging.output_dir={out}", "logging.part_seconds=true"]),
        progress=False)
  rows = read_progress(out / "part_seconds.csv")
  iterations = len(read_progress(out / "progress.csv"))
  assert [(int(r["iteration"]), int(r["worker"])) for r in rows] == [
      (i, w) for i in range(1, iterations + 1) for w in range(len(rows) // iterations)]
  assert all(0 < float(r["physics"]) < float(r["batch"]) for r in rows)
  with pytest.raises(ValueError, match="part_seconds needs"):
    train(load_config(overrides=[*TINY, "collector.kind=multisync", "collector.total_frames=400",
                                 f"logging.output_dir={tmp_path / 'b'}",
                                 "logging.part_seconds=true"]), progress=False)


def test_the_fork_server_loads_a_workers_first_step_without_starting_threads():
  # In a fresh interpreter, as the fork server imports it last: after the
  # warm-up the compiled functions of a worker's step are loaded, and no numba
  # thread pool (which a fork would inherit half-alive) has started.
  assert WORKER_MODULES[-1] == "agents.training.worker_warmup"
  script = "; ".join(["import agents.training.worker_warmup",
                      "from graspsuite.tasks import batch_state, episode_state",
                      "from graspsuite.batched import physics",
                      "import numba.np.ufunc.parallel as pool",
                      "print(len(batch_state._measure_worlds.signatures),"
                      " len(batch_state._perceive_worlds.signatures),"
                      " len(physics._advance_serial.signatures),"
                      " len(episode_state.advance_episodes.signatures), pool._is_initialized)"])
  out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                       cwd=pathlib.Path(__file__).parents[1])
  loaded = out.stdout.split()
  assert [int(n) >= 1 for n in loaded[:4]] == [True] * 4, out.stdout
  assert loaded[4] == "False"
