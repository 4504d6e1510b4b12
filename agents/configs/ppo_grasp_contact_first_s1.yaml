# The default recipe (contact first) with seed 1, the long run of the
# recipe's four-seed comparison (docs/training.md, "How much the seed
# matters"): at 960 k frames it lifted in 95 % of 20 static, 100 % of 20
# dynamic re-grasp and 95 % of 20 close-finger re-grasp trials on the arm.
# runs/ppo_contact_first_s1/README.md lists the stretches of the run.
defaults_from: ppo_grasp.yaml
seed: 1
logging:
  output_dir: runs/ppo_contact_first_s1
  tensorboard: false
collector:
  envs_per_worker: 8             # as the runs recorded from this config trained (the default is now 16)
