# The recipe with contact found first (docs/training.md, "How much the seed
# matters"): the object velocity penalty at the paper's -2 for the first
# 480 k frames, then at -10: the default config's curriculum, here with
# seed 2, one of the seeds that never found the cube without it. One command
# trains both stages:
#   python -m agents.train --config agents/configs/ppo_grasp_contact_first.yaml
# (runs/ppo_contact_first trained them as two commands, stage 1 with
# curriculum=[] env.task_kwargs.reward_weights.obj_vel=-2.0
# collector.total_frames=480000, then --resume: the same run.)
# runs/ppo_contact_first/README.md lists the stretches of the run.
defaults_from: ppo_grasp.yaml
seed: 2
env:
  task_kwargs:
    mount: floating
    lift_probability: 1.0
    train_hold_steps: 250
    reward_weights:
      obj_vel: -10.0
logging:
  output_dir: runs/ppo_contact_first
  tensorboard: false
collector:
  envs_per_worker: 8             # as the runs recorded from this config trained (the default is now 16)
