# The arm fine-tune of the seed-4 16-world run, as the shipped recipe
# fine-tunes its floating run: a new run from the weights and normaliser of
# runs/ppo_worlds16_s4/checkpoint.pt on the arm mount, at a lower step size,
# p_objVel -10 throughout. runs/ppo_worlds16_s4_arm/README.md lists its
# stretches and evaluations.
defaults_from: ppo_grasp_worlds16_s4.yaml
init_from: runs/ppo_worlds16_s4/checkpoint.pt
curriculum: []                  # contact was found on the floating mount
env:
  task_kwargs:
    mount: arm
ppo:
  lr: 1.0e-4
collector:
  total_frames: 1200000
logging:
  output_dir: runs/ppo_worlds16_s4_arm
