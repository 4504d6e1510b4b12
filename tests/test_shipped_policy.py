"""Regression: the shipped checkpoint grasps and lifts (deterministic, seeded)."""

import pathlib

import pytest

from agents.evaluation.policies import SHIPPED_CHECKPOINT, TrainedPolicy
from agents.training.checkpoint import load_checkpoint
from graspsuite import suite

REPOSITORY = pathlib.Path(__file__).resolve().parents[1]


def test_the_shipped_policy_lifts_the_cube_on_static_in_9_of_10_trials():
  policy = TrainedPolicy(SHIPPED_CHECKPOINT)
  env = suite.load("grasp", "static", seed=0, task_kwargs={"test": "lift"})
  lifted = []
  for seed in range(10):
    env.random_state.seed(10_000 + seed)  # apart from the seeds the tables report
    policy.reset()
    timestep = env.reset()
    while not timestep.last():
      timestep = env.step(policy(timestep.observation))
    lifted.append(bool(env.task.episode_metrics["lift"]))
  assert sum(lifted) >= 9, lifted


def test_the_shipped_checkpoint_is_a_trained_run():
  # A fine-tune counts its own frames; the runs it started from, each
  # committed and named by its config's init_from, count theirs.
  frames, path, links = 0, SHIPPED_CHECKPOINT, 0
  while path is not None:
    state = load_checkpoint(path)
    frames += state["frames"]
    start = state["config"].get("init_from")
    path = REPOSITORY / start if start else None
    links += 1
  assert links >= 2 and frames >= 5_000_000, (links, frames)
  with pytest.raises(FileNotFoundError):
    TrainedPolicy(SHIPPED_CHECKPOINT.with_name("missing.pt"))


def test_the_policies_shipped_before_are_kept_in_its_chain():
  previous = TrainedPolicy(REPOSITORY / "runs/ppo_worlds16_s4_arm/iteration_00555.pt")
  assert (previous.iteration, previous.frames) == (555, 2_220_000)
  last = TrainedPolicy(REPOSITORY / "runs/ppo_objvel30/checkpoint.pt")
  assert (last.iteration, last.frames) == (200, 800_000)
  before = TrainedPolicy(REPOSITORY / "runs/ppo_objvel30_long/iteration_00400.pt")
  assert (before.iteration, before.frames) == (400, 1_600_000)
  # The shipped file is iteration 400 of runs/ppo_objvel60, committed there.
  same_run = REPOSITORY / "runs/ppo_objvel60/iteration_00400.pt"
  assert SHIPPED_CHECKPOINT.read_bytes() == same_run.read_bytes()
  shipped = load_checkpoint(SHIPPED_CHECKPOINT)
  assert (shipped["iteration"], shipped["frames"]) == (400, 1_600_000)
  assert shipped["config"]["init_from"] == "runs/ppo_objvel30_long/iteration_00400.pt"
  assert shipped["config"]["env"]["task_kwargs"]["reward_weights"]["obj_vel"] == -60.0


# Lift rates the shipped policy keeps on 20 fresh trials a row, far enough
# under what it achieves on seeds 1000-1099 (100, 100, 75, 100, 99, 94 %,
# README) that neither a CPU's round-off nor the draw of seeds crosses them.
LONG_TRIALS = 20
LIFT_FLOORS = {"static": 0.85, "dynamic_5n": 0.85, "dynamic_8n": 0.45,
               "close_finger_regrasp": 0.85, "shallow_regrasp": 0.85, "dynamic_regrasp": 0.7}


@pytest.mark.long
def test_the_shipped_policy_keeps_its_table_i_rates_and_recovers_within_2_s(tmp_path):
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  summary = evaluate("trained", str(SHIPPED_CHECKPOINT), trials=LONG_TRIALS, seed=20_000,
                     workers=2, output=tmp_path, plot=False, progress=False)
  lifts = {row: result["lift"] for row, result in summary["rows"].items()}
  assert all(lifts[row] >= floor for row, floor in LIFT_FLOORS.items()), lifts
  for row in ("close_finger_regrasp", "shallow_regrasp", "dynamic_regrasp"):
    assert summary["rows"][row]["recovery_time"] < 2.0, (row, summary["rows"][row])
