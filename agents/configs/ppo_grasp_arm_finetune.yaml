# Fine-tuning on the arm mount from the floating-mount run: the same task,
# reward and scales; the arm's joint limits and tracking now end or shape
# episodes. A new run (its own iterations and optimiser) from the weights and
# normaliser of runs/ppo_floating_lift/checkpoint.pt, at a lower step size.
defaults_from: ppo_grasp_floating_lift.yaml
init_from: runs/ppo_floating_lift/checkpoint.pt
env:
  task_kwargs:
    mount: arm
ppo:
  lr: 1.0e-4
logging:
  output_dir: runs/ppo_arm_finetune
