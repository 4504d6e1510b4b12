# The arm fine-tune of the seed-1 contact-first run, as the shipped recipe
# fine-tunes its floating run: a new run from the weights and normaliser of
# runs/ppo_contact_first_s1/checkpoint.pt (5.51 M frames) on the arm mount,
# at a lower step size, p_objVel -10 throughout.
defaults_from: ppo_grasp_contact_first_s1.yaml
init_from: runs/ppo_contact_first_s1/checkpoint.pt
curriculum: []                  # contact was found on the floating mount
env:
  task_kwargs:
    mount: arm
ppo:
  lr: 1.0e-4
collector:
  total_frames: 1600000
logging:
  output_dir: runs/ppo_contact_first_s1_arm
