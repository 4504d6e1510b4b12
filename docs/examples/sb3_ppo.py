"""Stable-Baselines3 PPO on a graspsuite task through Gymnasium.

    pip install stable-baselines3
    python docs/examples/sb3_ppo.py --timesteps 4096

A few thousand steps show the plumbing, not a grasp: the suite's own
TorchRL trainer (``python -m agents.train``) is the tuned path.
"""

from __future__ import annotations

import argparse

import gymnasium
from stable_baselines3 import PPO

import graspsuite.gym  # noqa: F401  (registers the ids)


def main(timesteps=4096, env_id="graspsuite/Grasp-train-floating-v0", seed=0):
  env = gymnasium.make(env_id)
  model = PPO("MlpPolicy", env, n_steps=1024, batch_size=256, seed=seed, verbose=0,
              policy_kwargs={"net_arch": [64, 64]})  # the paper's two layers of 64
  model.learn(total_timesteps=timesteps)
  observation, _ = env.reset(seed=seed)
  action, _ = model.predict(observation, deterministic=True)
  env.close()
  return model, action


if __name__ == "__main__":
  parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  parser.add_argument("--timesteps", type=int, default=4096)
  parser.add_argument("--env-id", default="graspsuite/Grasp-train-floating-v0")
  args = parser.parse_args()
  _, first_action = main(args.timesteps, args.env_id)
  print("trained; first deterministic action:", first_action)
