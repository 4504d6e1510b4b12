# The long run's config: the floating mount (faster, no arm limits), half of
# the training episodes going on into a lift and a 2 s hold, and the object
# velocity penalty at -10 instead of the paper's -2 (docs/training.md).
defaults_from: ppo_grasp.yaml
env:
  task_kwargs:
    mount: floating
    lift_probability: 0.5
    reward_weights:
      obj_vel: -10.0
logging:
  output_dir: runs/ppo_floating_lift
  tensorboard: false
