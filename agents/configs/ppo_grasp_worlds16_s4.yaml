# The default recipe (contact first, 16 worlds a worker) with seed 4, the
# long run of the 16-world sweep (docs/training.md, "Sixteen worlds a
# worker"): at 960 k frames it lifted in 100 % of 20 static and 100 % of 20
# dynamic re-grasp trials on the arm (70 / 40 % of 10 on the floating mount).
# runs/ppo_worlds16_s4/README.md lists the stretches of the run.
defaults_from: ppo_grasp.yaml
seed: 4
logging:
  output_dir: runs/ppo_worlds16_s4
  tensorboard: false
