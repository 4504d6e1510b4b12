"""Regression: the shipped checkpoint grasps and lifts (deterministic, seeded)."""

import pathlib

import pytest
from omegaconf import OmegaConf

from agents.evaluation.policies import SHIPPED_CHECKPOINT, TrainedPolicy
from agents.training.branching import first_difference
from agents.training.checkpoint import load_checkpoint
from agents.training.config import load_config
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


def test_the_shipped_checkpoint_is_the_recipes_choice_on_seed_0():
  # `python -m agents.experiments.recipe --seeds 0` makes it again: the
  # default config from scratch on seed 0, its in-run selection's best.pt.
  assert SHIPPED_CHECKPOINT.read_bytes() == (REPOSITORY / "runs/recipe_s0/best.pt").read_bytes()
  shipped = load_checkpoint(SHIPPED_CHECKPOINT)
  assert (shipped["iteration"], shipped["frames"]) == (2300, 9_200_000)
  trained, default = shipped["config"], load_config()
  assert trained["init_from"] is None and trained["seed"] == 0
  # It trains as the default recipe does, stage by stage (a field written out
  # at its default is the one left out; where it logged does not count).
  assert first_difference(OmegaConf.create(trained), default) is None
  assert first_difference(OmegaConf.create(trained), load_config(overrides=["ppo.lr=2e-4"]))
  with pytest.raises(FileNotFoundError):
    TrainedPolicy(SHIPPED_CHECKPOINT.with_name("missing.pt"))


# Lift rates the shipped policy keeps on 20 fresh trials a row, far enough
# under what it achieves on seeds 1000-1099 (100, 97, 73, 100, 97, 97 %,
# README: at least 2.5 standard deviations of 20 trials) that neither a CPU's
# round-off nor the draw of seeds crosses them.
LONG_TRIALS = 20
LIFT_FLOORS = {"static": 0.85, "dynamic_5n": 0.85, "dynamic_8n": 0.45,
               "close_finger_regrasp": 0.85, "shallow_regrasp": 0.85, "dynamic_regrasp": 0.85}


@pytest.mark.long
def test_the_shipped_policy_keeps_its_table_i_rates_and_recovers_within_2_s(tmp_path):
  from agents.evaluation.protocol import evaluate  # pylint: disable=import-outside-toplevel
  summary = evaluate("trained", str(SHIPPED_CHECKPOINT), trials=LONG_TRIALS, seed=20_000,
                     workers=2, output=tmp_path, plot=False, progress=False)
  lifts = {row: result["lift"] for row, result in summary["rows"].items()}
  assert all(lifts[row] >= floor for row, floor in LIFT_FLOORS.items()), lifts
  for row in ("close_finger_regrasp", "shallow_regrasp", "dynamic_regrasp"):
    assert summary["rows"][row]["recovery_time"] < 2.0, (row, summary["rows"][row])
