# A fine-tune of the shipped policy (agents/checkpoints/ppo_grasp.pt) on the
# arm with half the training episodes starting in the two special initial
# states (beta 0.5: one in four each, against one in ten at the default 0.8),
# aimed at the close-finger re-grasp row's recovery time (1.96 s against the
# paper's 0.92 s). The same task, reward and scales as the shipped policy's
# fine-tune (runs/ppo_arm_finetune), lr 1e-4, a new optimiser.
defaults_from: ppo_grasp_arm_finetune.yaml
init_from: agents/checkpoints/ppo_grasp.pt
env:
  task_kwargs:
    beta: 0.5
collector:
  total_frames: 1200000
logging:
  output_dir: runs/ppo_shipped_regrasp
