# The long run's config: the floating mount (faster, no arm limits), every
# training episode going on into the lift and a 5 s hold, and the object
# velocity penalty at -10 instead of the paper's -2 (docs/training.md).
# runs/ppo_floating_lift/README.md lists the settings of each stretch.
defaults_from: ppo_grasp.yaml
curriculum: []                  # trained before the contact-first stage: -10 throughout
env:
  task_kwargs:
    mount: floating
    lift_probability: 1.0
    train_hold_steps: 250
    reward_weights:
      obj_vel: -10.0
logging:
  output_dir: runs/ppo_floating_lift
  tensorboard: false
collector:
  envs_per_worker: 8             # as the runs recorded from this config trained (the default is now 16)
