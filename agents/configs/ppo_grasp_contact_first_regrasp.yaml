# A second arm fine-tune of the contact-first run, from
# runs/ppo_contact_first_arm/checkpoint.pt, with half the training episodes
# starting in the two special initial states (beta 0.5: one in four each,
# against one in ten at the paper-unspecified default 0.8). The full tables
# of that checkpoint lifted on close-finger re-grasp in 67 % of 100 trials,
# most failures flinging the cube out of the workspace within 0.8 s as the
# fingers open (runs/ppo_contact_first_regrasp/README.md).
defaults_from: ppo_grasp_contact_first_arm.yaml
init_from: runs/ppo_contact_first_arm/checkpoint.pt
env:
  task_kwargs:
    beta: 0.5
collector:
  total_frames: 2400000
logging:
  output_dir: runs/ppo_contact_first_regrasp
