"""PPO machinery on a tiny budget: it runs, checkpoints, reloads and resumes."""

import csv
import math

import numpy as np
import pytest
import torch

from agents.evaluation.policies import TrainedPolicy
from agents.training.checkpoint import load_checkpoint
from agents.training.collectors import worker_props
from agents.training.config import CONFIG_DIR, load_config
from agents.training.loop import train
from graspsuite import suite

TINY = ["collector.kind=single", "collector.envs_per_worker=1", "collector.frames_per_batch=200",
        "ppo.minibatch_size=100", "ppo.epochs=2", "normalization.init_steps=100",
        "logging.tensorboard=false", "logging.checkpoint_every=1",
        "env.task_kwargs.mount=floating"]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
  out = tmp_path_factory.mktemp("ppo")
  config = load_config(overrides=TINY + ["collector.total_frames=400", f"logging.output_dir={out}",
                                         "logging.snapshot_every=2"])
  summary = train(config, progress=False)
  return out, summary


def _rows(out):
  with open(out / "progress.csv", newline="") as handle:
    return list(csv.DictReader(handle))


def test_two_iterations_give_finite_losses_and_a_checkpoint(tiny_run):
  out, summary = tiny_run
  assert summary["iterations"] == 2 and summary["frames"] == 400
  rows = _rows(out)
  assert [int(r["iteration"]) for r in rows] == [1, 2]
  for row in rows:
    for key in ("loss_objective", "loss_critic", "fps"):
      assert math.isfinite(float(row[key]))
  state = load_checkpoint(out / "checkpoint.pt")
  assert state["iteration"] == 2 and state["frames"] == 400
  # The normaliser statistics were estimated, not left at zero mean, unit std.
  assert not torch.allclose(state["actor"]["module.0.module.0.scale"], torch.ones(17))
  # logging.snapshot_every=2 kept iteration 2's weights beside the checkpoint.
  assert sorted(path.name for path in (out / "snapshots").iterdir()) == ["iteration_00002.pt"]
  snapshot = load_checkpoint(out / "snapshots" / "iteration_00002.pt")
  assert snapshot["iteration"] == 2
  for key, value in state["actor"].items():
    assert torch.equal(snapshot["actor"][key], value)


def test_reloaded_checkpoint_gives_identical_deterministic_actions(tiny_run):
  out, _ = tiny_run
  env = suite.load("grasp", "static", seed=3)
  observation = env.reset().observation
  first, second = TrainedPolicy(out / "checkpoint.pt"), TrainedPolicy(out / "checkpoint.pt")
  np.testing.assert_array_equal(first(observation), second(observation))
  assert np.all(np.abs(first(observation)) <= [1, 1, 1, 2, 2, 2])


def test_resume_continues_from_the_saved_iteration(tiny_run, tmp_path):
  out, _ = tiny_run
  resumed_dir = tmp_path / "resumed"
  resumed_dir.mkdir()
  (resumed_dir / "checkpoint.pt").write_bytes((out / "checkpoint.pt").read_bytes())
  # A killed run may have logged an iteration after its last checkpoint.
  rows = (out / "progress.csv").read_text().splitlines()
  (resumed_dir / "progress.csv").write_text("\n".join(rows + [rows[-1].replace("2,400", "3,600", 1)])
                                            + "\n")
  before = load_checkpoint(resumed_dir / "checkpoint.pt")
  config = load_config(overrides=TINY + ["collector.total_frames=600",
                                         f"logging.output_dir={resumed_dir}"])
  summary = train(config, resume=True, progress=False)
  assert summary["iterations"] == 3 and summary["frames"] == 600
  assert [int(r["iteration"]) for r in _rows(resumed_dir)] == [1, 2, 3]
  after = load_checkpoint(resumed_dir / "checkpoint.pt")
  # Same normaliser statistics; the optimiser went on counting its steps.
  torch.testing.assert_close(after["actor"]["module.0.module.0.loc"],
                             before["actor"]["module.0.module.0.loc"])
  steps_before = before["optimizer"]["state"][0]["step"]
  assert after["optimizer"]["state"][0]["step"] == steps_before + 2 * 2  # 2 epochs x 2 minibatches


def test_unknown_overrides_and_collectors_are_rejected(tmp_path):
  with pytest.raises(ValueError, match="bad override"):
    load_config(overrides=["ppo.learning_rate=1"])
  config = load_config(overrides=TINY + ["collector.kind=mpi", f"logging.output_dir={tmp_path}"])
  with pytest.raises(ValueError, match="valid: single, multisync, lean, ray"):
    train(config, progress=False)


def test_seeded_two_worker_runs_repeat_exactly(tmp_path):
  # The default collector (lean, compiled draw); TorchRL's multisync gives the
  # lean collector's batches bit for bit (tests/test_lean_collector.py).
  losses = []
  for run in ("a", "b"):
    config = load_config(overrides=TINY + [
        "collector.kind=lean", "collector.workers=2", "collector.total_frames=800",
        "collector.frames_per_batch=400", f"logging.output_dir={tmp_path / run}"])
    train(config, progress=False)
    losses.append([(r["loss_objective"], r["loss_critic"]) for r in _rows(tmp_path / run)])
  assert len(losses[0]) == 2
  assert losses[0] == losses[1]


def test_a_variant_config_and_the_command_line_may_add_task_kwargs(tmp_path):
  variant = tmp_path / "variant.yaml"
  variant.write_text("defaults_from: " + str(CONFIG_DIR / "ppo_grasp.yaml") + "\n"
                     "env:\n  task_kwargs:\n    reward_weights:\n      obj_vel: -10.0\n")
  config = load_config(variant, ["env.task_kwargs.lift_probability=0.5",
                                 "env.task_kwargs.reward_weights.contact=1.0"])
  assert dict(config.env.task_kwargs.reward_weights) == {"obj_vel": -10.0, "contact": 1.0}
  assert config.env.task_kwargs.lift_probability == 0.5
  with pytest.raises(ValueError, match="bad override"):
    load_config(variant, ["network.width=3"])


def test_reward_scale_shrinks_the_critic_targets_not_the_logged_return(tmp_path):
  rows = {}
  for scale in ("1.0", "0.01"):
    config = load_config(overrides=TINY + [
        "collector.total_frames=400", f"ppo.reward_scale={scale}", "ppo.epochs=1",
        "env.task_kwargs.lift_probability=0.0", f"logging.output_dir={tmp_path / scale}"])
    train(config, progress=False)
    rows[scale] = _rows(tmp_path / scale)[0]
  # Same seed, same first batch: same episode terms logged, unscaled.
  for key in ("term_dist_tips", "term_contact"):
    assert rows["1.0"].get(key) == rows["0.01"].get(key)
  assert float(rows["0.01"]["loss_critic"]) < 0.01 * float(rows["1.0"]["loss_critic"])


def test_episode_tracker_counts_episodes_ended_by_unstable_physics():
  from tensordict import TensorDict  # pylint: disable=import-outside-toplevel
  from agents.training.loop import EpisodeTracker  # pylint: disable=import-outside-toplevel
  envs, steps = 2, 3
  done = torch.zeros(envs, steps, 1, dtype=torch.bool)
  done[0, 1] = done[1, 2] = True
  physics = torch.zeros(envs, steps, 1)
  physics[1, 2] = 1.0
  data = TensorDict({"next": TensorDict({
      "reward": torch.ones(envs, steps, 1), "reward_terms": torch.zeros(envs, steps, 6),
      "done": done, "stable_grasp": torch.zeros(envs, steps, 1), "physics_error": physics},
      batch_size=[envs, steps])}, batch_size=[envs, steps])
  finished = EpisodeTracker().update(data)
  assert finished.shape == (2, 2 + 6 + 2)
  assert finished[:, 0].tolist() == [2.0, 3.0]  # returns: 2 and 3 steps of reward 1
  assert finished[:, -2].tolist() == [0.0, 1.0]  # the second ended on unstable physics


def test_fine_tuning_starts_from_another_runs_weights_as_a_new_run(tiny_run, tmp_path):
  out, _ = tiny_run
  source = load_checkpoint(out / "checkpoint.pt")
  config = load_config(overrides=TINY + ["collector.total_frames=200", "ppo.lr=0.0",
                                         "curriculum=[]",
                                         f"init_from={out / 'checkpoint.pt'}",
                                         f"logging.output_dir={tmp_path}"])
  summary = train(config, progress=False)
  assert summary["iterations"] == 1 and summary["frames"] == 200
  tuned = load_checkpoint(tmp_path / "checkpoint.pt")
  for key, value in source["actor"].items():  # lr 0: the weights are the source's
    torch.testing.assert_close(tuned["actor"][key], value)
  assert tuned["config"]["init_from"] == str(out / "checkpoint.pt")


def test_a_checkpoint_of_another_network_says_what_differs(tiny_run, tmp_path):
  out, _ = tiny_run
  config = load_config(overrides=TINY + ["network.hidden=[32,32]", "collector.total_frames=200",
                                         f"init_from={out / 'checkpoint.pt'}",
                                         f"logging.output_dir={tmp_path}"])
  with pytest.raises(ValueError, match=r"network.hidden: checkpoint \[64, 64\], config \[32, 32\]"):
    train(config, progress=False)


def test_a_wider_critic_trains_beside_the_papers_actor_and_is_checked_on_resume(tmp_path):
  # network.critic_hidden widens the critic alone; the actor keeps hidden's
  # layers, and a checkpoint of another critic is refused by name.
  config = load_config(overrides=TINY + ["network.critic_hidden=[96]", "collector.total_frames=200",
                                         f"logging.output_dir={tmp_path}"])
  train(config, progress=False)
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  actor_shapes = [tuple(v.shape) for k, v in state["actor"].items() if k.endswith("weight")]
  critic_shapes = [tuple(v.shape) for k, v in state["critic"].items() if k.endswith("weight")]
  assert actor_shapes == [(64, 17), (64, 64), (6, 64)]
  assert critic_shapes == [(96, 17), (1, 96)]
  narrow = load_config(overrides=TINY + ["collector.total_frames=400",
                                         f"logging.output_dir={tmp_path}"])
  with pytest.raises(ValueError, match=r"network.critic_hidden: checkpoint \[96\], config None"):
    train(narrow, resume=True, progress=False)


def test_ray_workers_are_set_up_to_give_the_weight_sync_ten_minutes(monkeypatch):
  # Without starting Ray (a minute to minutes here): the setup hook that every
  # Ray worker runs is the function that lengthens the rendezvous's timeout.
  import importlib  # pylint: disable=import-outside-toplevel
  from torchrl.weight_update import _ray  # pylint: disable=import-outside-toplevel
  from agents.training.collectors import RAY_WEIGHT_SYNC_TIMEOUT, ray_init_config  # pylint: disable=import-outside-toplevel
  config = load_config(overrides=TINY + ["collector.kind=ray", "collector.workers=2"])
  init = ray_init_config(config, workers=2)
  assert init["num_cpus"] == 2 and init["address"] is None
  module, _, name = init["runtime_env"]["worker_process_setup_hook"].rpartition(".")
  monkeypatch.setattr(_ray, "_DIST_TIMEOUT", _ray._DIST_TIMEOUT)  # pylint: disable=protected-access
  getattr(importlib.import_module(module), name)()
  assert _ray._DIST_TIMEOUT == RAY_WEIGHT_SYNC_TIMEOUT  # pylint: disable=protected-access


# Long: Ray's start alone took 60-144 s here beside a training run, and the
# rendezvous up to its ten minutes (612 s beside a training run).
@pytest.mark.long
def test_ray_workers_give_the_weight_sync_ten_minutes(monkeypatch):
  pytest.importorskip("ray")
  monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
  config = load_config(overrides=TINY + ["collector.kind=ray", "collector.workers=2"])
  import ray  # pylint: disable=import-outside-toplevel
  from agents.training.collectors import RAY_WEIGHT_SYNC_TIMEOUT, ray_init_config  # pylint: disable=import-outside-toplevel
  ray.init(**ray_init_config(config, workers=2))  # the instance training would start
  try:
    @ray.remote(num_cpus=0)
    def rendezvous_timeout():
      from torchrl.weight_update import _ray  # pylint: disable=import-outside-toplevel
      return _ray._DIST_TIMEOUT  # pylint: disable=protected-access
    assert ray.get(rendezvous_timeout.remote()) == RAY_WEIGHT_SYNC_TIMEOUT
  finally:
    ray.shutdown()


@pytest.mark.long
def test_two_ray_iterations_on_a_local_instance_with_two_workers(tmp_path, monkeypatch):
  pytest.importorskip("ray")
  monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
  config = load_config(overrides=TINY + [
      "collector.kind=ray", "collector.workers=2", "collector.total_frames=400",
      f"logging.output_dir={tmp_path}"])
  import ray  # pylint: disable=import-outside-toplevel
  from agents.training.collectors import RAY_WEIGHT_SYNC_TIMEOUT, ray_init_config  # pylint: disable=import-outside-toplevel
  ray.init(**ray_init_config(config, workers=2))  # the instance training would start
  try:
    summary = train(config, progress=False)
    from torchrl.weight_update import _ray  # pylint: disable=import-outside-toplevel
    assert _ray._DIST_TIMEOUT == RAY_WEIGHT_SYNC_TIMEOUT  # pylint: disable=protected-access
  finally:
    ray.shutdown()
  assert summary["iterations"] == 2 and summary["frames"] == 400
  assert [int(r["frames"]) for r in _rows(tmp_path)] == [200, 400]
  state = load_checkpoint(tmp_path / "checkpoint.pt")
  assert state["frames"] == 400 and state["config"]["collector"]["kind"] == "ray"


def _weights_after(tmp_path, name, extra):
  out = tmp_path / name
  config = load_config(overrides=TINY + ["collector.envs_per_worker=2", "collector.total_frames=400",
                                         f"logging.output_dir={out}"] + extra)
  train(config, progress=False)
  return load_checkpoint(out / "checkpoint.pt")["actor"]


def test_batched_and_composer_backends_train_to_the_same_weights(tmp_path):
  # Same transitions bit for bit, same sampling noise: the same update.
  composer = _weights_after(tmp_path, "composer", ["env.backend=composer"])
  batched = _weights_after(tmp_path, "batched", ["env.backend=batched"])
  assert composer.keys() == batched.keys()
  for key in composer:
    torch.testing.assert_close(composer[key], batched[key], rtol=0, atol=0, msg=key)


def test_a_mixed_training_distribution_cycles_props_over_all_workers_worlds(tmp_path):
  assert worker_props(["cube", "cube", "can"], 0, 4) == ["cube", "cube", "can", "cube"]
  assert worker_props(["cube", "cube", "can"], 1, 4) == ["cube", "can", "cube", "cube"]
  assert worker_props(None, 1, 4) is None
  # Worlds of different objects train alike on both backends (no stages:
  # the default's floating stages set their own mix).
  props = ["env.props=[cube,cylinder]", "curriculum=[]"]
  composer = _weights_after(tmp_path, "composer_props", props + ["env.backend=composer"])
  batched = _weights_after(tmp_path, "batched_props", props + ["env.backend=batched"])
  cube = _weights_after(tmp_path, "cube_only", ["env.backend=batched", "curriculum=[]"])
  for key in composer:
    torch.testing.assert_close(composer[key], batched[key], rtol=0, atol=0, msg=key)
  assert any(not torch.equal(batched[key], cube[key]) for key in cube)  # the cylinder mattered
  config = load_config(overrides=TINY + ["env.props=[cube,teapot]", f"logging.output_dir={tmp_path}"])
  with pytest.raises(ValueError, match="teapot"):
    train(config, progress=False)


def test_unknown_backend_and_loss_are_refused(tmp_path):
  for override, match in (("env.backend=gpu", "env.backend"), ("ppo.loss=fast", "ppo.loss"),
                          ("env.task_kwargs.breakaway=true", "breakaway")):
    config = load_config(overrides=TINY + [override, f"logging.output_dir={tmp_path}"])
    with pytest.raises(ValueError, match=match):
      train(config, progress=False)


def test_backends_train_to_the_same_weights_with_worker_processes(tmp_path):
  # The default collector: worker processes, each with its own worlds.
  workers = ["collector.kind=lean", "collector.workers=2"]
  composer = _weights_after(tmp_path, "composer_workers", workers + ["env.backend=composer"])
  batched = _weights_after(tmp_path, "batched_workers", workers + ["env.backend=batched"])
  for key in composer:
    torch.testing.assert_close(composer[key], batched[key], rtol=0, atol=0, msg=key)


@pytest.mark.parametrize("path", sorted(CONFIG_DIR.glob("*.yaml")), ids=lambda path: path.name)
def test_every_config_loads(path):
  config = load_config(path)
  assert ("grasp", config.env.task) in suite.ALL_TASKS and int(config.collector.total_frames) > 0


RUNS = CONFIG_DIR.parents[1] / "runs"


@pytest.mark.parametrize("run", sorted(path.parent.name for path in RUNS.glob("*/config.yaml")))
def test_each_committed_run_resumes_with_its_config(run):
  # `python -m agents.train --resume --config runs/<name>/config.yaml`
  # continues runs/<name>: the config writes there, and its networks are
  # those of the checkpoint.
  from agents.training.agent import check_same_networks  # pylint: disable=import-outside-toplevel
  config = load_config(RUNS / run / "config.yaml")
  assert str(config.logging.output_dir) == f"runs/{run}" and (RUNS / run / "README.md").exists()
  checkpoint = RUNS / run / "checkpoint.pt"
  check_same_networks(config, load_checkpoint(checkpoint), checkpoint)


def test_every_run_folder_has_its_config():
  assert sorted(path.name for path in RUNS.iterdir() if path.is_dir()) == sorted(
      path.parent.name for path in RUNS.glob("*/config.yaml"))
