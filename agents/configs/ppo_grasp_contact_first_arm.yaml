# The arm fine-tune of the contact-first run, as the shipped recipe
# fine-tunes its floating run: a new run from the weights and normaliser of
# runs/ppo_contact_first/checkpoint.pt on the arm mount, at a lower step size.
defaults_from: ppo_grasp_contact_first.yaml
init_from: runs/ppo_contact_first/checkpoint.pt
curriculum: []                  # contact was found on the floating mount: -10 throughout
env:
  task_kwargs:
    mount: arm
ppo:
  lr: 1.0e-4
logging:
  output_dir: runs/ppo_contact_first_arm
