# The paper's literal set-up: arm mount, the paper's six weights
# (1, 1, 2, 10, -1, -2), 400-step learning paths with no lift. Contacts are
# still counted as regions (contact_count: points for the literal count).
defaults_from: ppo_grasp.yaml
curriculum: []                  # the paper: one weight (-2) throughout
env:
  task_kwargs:
    mount: arm
    lift_probability: 0.0
    reward_weights:
      obj_vel: -2.0
logging:
  output_dir: outputs/ppo_grasp_paper
collector:
  envs_per_worker: 8             # as the runs recorded from this config trained (the default is now 16)
